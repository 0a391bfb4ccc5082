// Design jobs: one hand for a family of parts. The launch form (parts from stored objects and error
// regions, candidate hands as lists) or a pasted DesignSpec, the list, and a design's view: the
// candidate table, the figure of every candidate against its total cycle time, and for the best hand
// each part's optimal robust strategy with its R_a and R_g (Fig. 17).

import { useState } from 'preact/hooks';
import { ErrorNote, Exports, Loading, fmt, paramsText, shortId, when } from '../components/common';
import { LaunchCard } from '../components/DocumentForm';
import { NamedForm, SelectField, TextField, num } from '../components/form';
import { JobProgress } from '../components/JobProgress';
import { JobList } from '../components/ListView';
import { SpecField } from '../components/SpecSelect';
import { usePolledJob } from '../hooks';
import { label as ul, show, siOf, useQuantity, useUnits } from '../units';
import type { DesignCandidate, DesignHand, DesignJob, DesignPart } from '../types';

/** Numbers typed as a list (commas or spaces); whatever is not a number is NaN, for the server to name. */
function numbers(text: string): number[] {
  return text
    .split(/[,;\s]+/)
    .filter(Boolean)
    .map(Number);
}

interface PartRow {
  name: string;
  objectId: string;
  raId: string;
  weight: string;
}

const NEW_PART: PartRow = { name: '', objectId: '', raId: '', weight: '1' };

function DesignForm({ onCreated }: { onCreated: (id: string) => void }) {
  const units = useUnits();
  const [parts, setParts] = useState<PartRow[]>([{ ...NEW_PART }]);
  const [fingers, setFingers] = useState('3, 4');
  const [radii, setRadii] = useState(units.length === 'mm' ? '4, 6' : '0.004, 0.006');
  const [friction, setFriction] = useState('0');
  const [spaceId, setSpaceId] = useState('');
  const [gridStep, setGridStep] = useQuantity('length', 0.001);
  const [method, setMethod] = useState('active');
  const setPart = (i: number, change: Partial<PartRow>) => setParts(parts.map((p, k) => (k === i ? { ...p, ...change } : p)));
  const build = () => ({
    parts: parts.map((p, i) => ({
      name: p.name.trim() || `part ${i + 1}`,
      object_id: p.objectId || null,
      ra_id: p.raId || null,
      weight: num(p.weight),
    })),
    hands: {
      kind: 'chuck',
      fingers: numbers(fingers),
      finger_radius: numbers(radii).map((r) => siOf('length', String(r))),
      friction: numbers(friction),
    },
    space_id: spaceId || null,
    grid_step: siOf('length', gridStep),
    method,
  });
  return (
    <NamedForm
      path="/api/designs"
      label="New design"
      heading="Design one hand for a family of parts"
      submitLabel="Launch design"
      build={build}
      onSent={(job: { id: string }) => onCreated(job.id)}
    >
      <fieldset class="design-parts">
        <legend>Parts</legend>
        {parts.map((p, i) => (
          <div class="row" key={i}>
            <TextField label={`Part ${i + 1} name`} pointer={`/parts/${i}/name`} value={p.name} onInput={(v) => setPart(i, { name: v })} />
            <SpecField
              label={`Part ${i + 1} object`}
              pointer={[`/parts/${i}/object_id`, `/parts/${i}/object`]}
              deep
              path="/api/objects"
              value={p.objectId}
              onChange={(v) => setPart(i, { objectId: v })}
            />
            <SpecField
              label={`Part ${i + 1} error region R_a`}
              pointer={[`/parts/${i}/ra_id`, `/parts/${i}/ra`]}
              deep
              path="/api/error-regions"
              value={p.raId}
              onChange={(v) => setPart(i, { raId: v })}
            />
            <TextField
              label={`Part ${i + 1} weight`}
              pointer={`/parts/${i}/weight`}
              hint="its share of the cycle"
              inputMode="decimal"
              value={p.weight}
              onInput={(v) => setPart(i, { weight: v })}
            />
          </div>
        ))}
        <div class="form-actions">
          <button type="button" class="secondary" onClick={() => setParts([...parts, { ...NEW_PART }])}>
            Add a part
          </button>
          {parts.length > 1 && (
            <button type="button" class="secondary" onClick={() => setParts(parts.slice(0, -1))}>
              Remove the last part
            </button>
          )}
        </div>
      </fieldset>
      <div class="row">
        <TextField label="Finger counts" pointer="/hands/fingers" hint="a list, e.g. 3, 4" value={fingers} onInput={setFingers} />
        <TextField
          label={ul('Finger radii', 'length', units)}
          pointer="/hands/finger_radius"
          hint="a list"
          value={radii}
          onInput={setRadii}
        />
        <TextField label="Fingertip frictions mu_c" pointer="/hands/friction" hint="a list; 0 for frictionless" value={friction} onInput={setFriction} />
      </div>
      <SpecField label="Strategy space (the hand's limits)" pointer={['/space_id', '/space']} deep path="/api/spaces" value={spaceId} onChange={setSpaceId} />
      <div class="row">
        <TextField
          label={ul('R_a lattice step', 'length', units)}
          pointer="/grid_step"
          inputMode="decimal"
          value={gridStep}
          onInput={setGridStep}
        />
        <SelectField
          label="Method"
          pointer="/method"
          value={method}
          onChange={setMethod}
          options={{ active: 'active (bounds and pruning, certified)', exhaustive: 'exhaustive (brute force)' }}
        />
      </div>
    </NamedForm>
  );
}

function handText(h: DesignHand): string {
  return `${h.fingers} fingers, r_F = ${show('length', h.finger_radius)}, mu_c = ${h.friction}`;
}

/** The best hand so far, as a running design's progress names it. */
function progressBest(j: DesignJob): { hand: DesignHand; total_time: number } | null {
  const b = j.progress.best as unknown as { hand?: DesignHand; total_time?: number } | null | undefined;
  return b?.hand && typeof b.total_time === 'number' ? { hand: b.hand, total_time: b.total_time } : null;
}

export function DesignsPage() {
  useUnits();
  return (
    <>
      <h1>Hand designs</h1>
      <div class="two-col">
        <LaunchCard kind="designs" label="How to describe the design" submitLabel="Launch design" form={DesignForm} />
        <JobList<DesignJob>
          title="Designs"
          kind="designs"
          label="Design"
          columns={[
            { label: 'Pairs', cell: (j) => `${j.progress.done} / ${j.progress.total}` },
            {
              label: 'Best hand',
              cell: (j) => {
                const b = j.result?.best ?? progressBest(j);
                return b ? `${handText(b.hand)}: ${fmt(b.total_time)} s` : '—';
              },
            },
          ]}
        />
      </div>
    </>
  );
}

function CandidateTable({ candidates }: { candidates: DesignCandidate[] }) {
  useUnits();
  return (
    <div class="table-wrap">
      <table class="candidates">
        <thead>
          <tr>
            <th scope="col">Hand</th>
            <th scope="col">Status</th>
            <th scope="col">Total [s]</th>
            <th scope="col">Bound [s]</th>
            <th scope="col">Parts no strategy serves</th>
            <th scope="col">Robustness</th>
            <th scope="col">Simulations</th>
          </tr>
        </thead>
        <tbody>
          {candidates.map((c, k) => (
            <tr key={k} class={`candidate ${c.status}`}>
              <td data-label="Hand">{handText(c.hand)}</td>
              <td data-label="Status">{c.status}</td>
              <td data-label="Total [s]">{c.total_time === null ? '—' : fmt(c.total_time)}</td>
              <td data-label="Bound [s]">{c.lower_bound === null ? '—' : fmt(c.lower_bound)}</td>
              <td data-label="Parts no strategy serves">{c.infeasible_parts.join(', ') || '—'}</td>
              <td data-label="Robustness">{c.robustness === null ? '—' : fmt(c.robustness)}</td>
              <td data-label="Simulations">{c.evaluations.toLocaleString()}</td>
            </tr>
          ))}
        </tbody>
      </table>
    </div>
  );
}

function BestParts({ id, parts }: { id: string; parts: DesignPart[] }) {
  const units = useUnits();
  return (
    <>
      {parts.map((p, k) => (
        <section class="card best-part" key={k} aria-labelledby={`bp-${k}`}>
          <h3 id={`bp-${k}`}>
            {p.name} (weight {p.weight})
          </h3>
          <dl class="facts">
            <div class="wide">
              <dt>Optimal robust strategy</dt>
              <dd class="part-optimum">{p.optimum ? paramsText(p.optimum.params, units) : '—'}</dd>
            </div>
            <div>
              <dt>T</dt>
              <dd>{p.optimum ? `${fmt(p.optimum.time)} s` : '—'}</dd>
            </div>
            <div>
              <dt>Ties</dt>
              <dd>{p.ties.length}</dd>
            </div>
            <div>
              <dt>R_g / R_a</dt>
              <dd>{p.rg_area === null ? 'not measured' : fmt(p.rg_area / p.ra_area)}</dd>
            </div>
          </dl>
          <img
            class="part-figure"
            src={`/api/designs/${id}/parts/${k}/strategy-plot`}
            alt={`${p.name}: the best hand's optimal robust strategy with R_a and its R_g`}
            loading="lazy"
          />
        </section>
      ))}
    </>
  );
}

export function DesignPage({ id }: { id: string }) {
  useUnits();
  const job = usePolledJob<DesignJob>(`/api/designs/${id}`);
  const j = job.data;
  if (!j) return <Loading what="the design" error={job.error} />;
  const r = j.result;
  const best = r?.best ?? progressBest(j);
  return (
    <>
      <h1>Design {j.name || shortId(j.id)}</h1>
      <div class="two-col">
        <section class="card" aria-labelledby="dj-h">
          <h2 id="dj-h">Job</h2>
          <JobProgress kind="designs" job={j} perSecond={job.perSecond} onChanged={job.reload} unit="pairs settled" />
          <dl class="facts">
            <div class="wide">
              <dt>{r ? 'Best hand' : 'Best hand so far'}</dt>
              <dd class="best-hand">{best ? `${handText(best.hand)}: total ${fmt(best.total_time)} s` : '—'}</dd>
            </div>
            {r && (
              <>
                <div>
                  <dt>Certified</dt>
                  <dd class="design-certified">{r.certified ? 'yes: no candidate beats it' : 'no'}</dd>
                </div>
                <div>
                  <dt>Searches</dt>
                  <dd>
                    {r.searches} of {r.pairs} pairs
                  </dd>
                </div>
                <div>
                  <dt>Simulations</dt>
                  <dd>{r.evaluations.toLocaleString()}</dd>
                </div>
              </>
            )}
          </dl>
          {r && (
            <Exports
              links={[
                { href: `/api/designs/${j.id}/plot`, label: 'Candidates SVG' },
                { href: `/api/designs/${j.id}/plot?format=png`, label: 'Candidates PNG' },
              ]}
            />
          )}
          <ErrorNote error={j.error ? new Error(j.error) : null} />
        </section>
        {r && (
          <section class="card" aria-labelledby="dc-h">
            <h2 id="dc-h">Candidate hands</h2>
            <CandidateTable candidates={r.candidates} />
            <img class="design-figure" src={`/api/designs/${j.id}/plot`} alt="Every candidate hand against its total cycle time" />
          </section>
        )}
      </div>
      {r?.best && (
        <section aria-labelledby="bh-h">
          <h2 id="bh-h">The best hand's strategy for each part (Fig. 17)</h2>
          <div class="two-col">
            <BestParts id={j.id} parts={r.best.parts} />
          </div>
        </section>
      )}
      <details class="card">
        <summary>DesignSpec JSON</summary>
        <pre class="json">{JSON.stringify(j.spec, null, 2)}</pre>
        <p class="hint">
          Created {when(j.created_at)}; finished {when(j.finished_at)}.
        </p>
      </details>
    </>
  );
}
