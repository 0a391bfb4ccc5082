// Search jobs: the launch form and list, and the search view of Figs. 16 and 17: objective and
// simulations against trial, trials in parameter space, the optimum's finger paths with R_a and R_g,
// and the ask/tell panel of bench-oracle searches.

import { useEffect, useMemo, useState } from 'preact/hooks';
import { get, messageOf, post } from '../api';
import { ErrorNote, Exports, Loading, PlotBox, fmt, paramsText, shortId, when } from '../components/common';
import { LaunchCard } from '../components/DocumentForm';
import { NamedForm, SelectField, TextField, SupportFields, num, useSupport } from '../components/form';
import { JobProgress } from '../components/JobProgress';
import { JobList } from '../components/ListView';
import { SpecField } from '../components/SpecSelect';
import { useGet, usePolledJob } from '../hooks';
import { objectivePlot, paramPlot, simulationsPlot } from '../plots';
import { label as ul, show, siOf, useQuantity, useUnits } from '../units';
import type { Optimum, Page, Proposal, SearchJob, Trial } from '../types';
import { CertificateFacts, RegionFigure } from './Regions';

function SearchForm({ onCreated }: { onCreated: (id: string) => void }) {
  const [objectId, setObjectId] = useState('');
  const [handId, setHandId] = useState('');
  const [raId, setRaId] = useState('');
  const [spaceId, setSpaceId] = useState('');
  const units = useUnits();
  const [gridStep, setGridStep] = useQuantity('length', 0.0005);
  const [method, setMethod] = useState('active');
  const [maxTrials, setMaxTrials] = useState('');
  const [seed, setSeed] = useState('1');
  const [oracle, setOracle] = useState('simulation');
  const support = useSupport();
  const build = () => {
    const body: Record<string, unknown> = {
      object_id: objectId || null,
      hand_id: handId || null,
      ra_id: raId || null,
      space_id: spaceId || null,
      grid_step: siOf('length', gridStep),
      method,
      seed: num(seed),
    };
    if (maxTrials.trim()) body.max_trials = num(maxTrials);
    if (oracle !== 'simulation') body.oracle = oracle;
    const sup = support.build();
    if (sup) body.support = sup;
    return body;
  };
  return (
    <NamedForm
      path="/api/searches"
      label="New search"
      heading="Search the optimal robust strategy"
      submitLabel="Launch search"
      build={build}
      onSent={(job: { id: string }) => onCreated(job.id)}
    >
      <SpecField label="Object" pointer={['/object_id', '/object']} deep path="/api/objects" value={objectId} onChange={setObjectId} />
      <SpecField label="Hand (searched parameters left out)" pointer={['/hand_id', '/fingers', '/motion']} deep path="/api/hands" value={handId} onChange={setHandId} />
      <SpecField label="Error region R_a" pointer={['/ra_id', '/ra']} deep path="/api/error-regions" value={raId} onChange={setRaId} />
      <SpecField label="Strategy space" pointer={['/space_id', '/space']} deep path="/api/spaces" value={spaceId} onChange={setSpaceId} />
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
          options={{ active: 'active', noda: 'noda (eq. 10)', random: 'random', exhaustive: 'exhaustive' }}
        />
      </div>
      <div class="row">
        <TextField
          label="Max trials"
          pointer="/max_trials"
          hint="blank: the whole space"
          inputMode="numeric"
          value={maxTrials}
          onInput={setMaxTrials}
        />
        <TextField label="Seed" pointer="/seed" inputMode="numeric" value={seed} onInput={setSeed} />
        <SelectField
          label="Trials answered by"
          pointer="/oracle"
          value={oracle}
          onChange={setOracle}
          options={{ simulation: 'the simulator', bench: 'the bench (ask/tell)' }}
        />
      </div>
      <SupportFields s={support} />
    </NamedForm>
  );
}

export function SearchesPage() {
  return (
    <>
      <h1>Strategy searches</h1>
      <div class="two-col">
        <LaunchCard kind="searches" label="How to describe the search" submitLabel="Launch search" form={SearchForm} />
        <JobList<SearchJob>
          title="Searches"
          kind="searches"
          label="Search"
          columns={[
            { label: 'Oracle', cell: (j) => j.oracle },
            { label: 'Trials', cell: (j) => `${j.progress.done} / ${j.progress.total}` },
            {
              label: 'Best',
              cell: (j) => {
                const b = j.result?.optimum ?? j.progress.best;
                return b ? `T = ${fmt(b.time)} s` : '—';
              },
            },
          ]}
        />
      </div>
    </>
  );
}

/** Every trial of a search, reloaded whenever `done` changes. */
function useTrials(id: string, done: number): { trials: Trial[]; error: unknown } {
  const [trials, setTrials] = useState<Trial[]>([]);
  const [error, setError] = useState<unknown>(null);
  useEffect(() => {
    let stop = false;
    (async () => {
      try {
        const all: Trial[] = [];
        for (let offset = 0; ; offset += 500) {
          const page = await get<Page<Trial>>(`/api/searches/${id}/trials`, { offset, limit: 500 });
          all.push(...page.items);
          if (all.length >= page.total || page.items.length === 0) break;
        }
        if (!stop) {
          setTrials(all);
          setError(null);
        }
      } catch (e) {
        if (!stop) setError(e);
      }
    })();
    return () => {
      stop = true;
    };
  }, [id, done]);
  return { trials, error };
}

function TrialsTable({ trials }: { trials: Trial[] }) {
  useUnits();
  const [offset, setOffset] = useState(0);
  const [filter, setFilter] = useState<'all' | 'feasible' | 'infeasible'>('all');
  const size = 10;
  const shown = trials.filter((t) => filter === 'all' || (filter === 'feasible') === t.feasible);
  const page = shown.slice(offset, offset + size);
  return (
    <div class="trials">
      <div class="filters">
        <div class="field inline">
          <label for="trial-filter">Show</label>
          <select
            id="trial-filter"
            value={filter}
            onChange={(e) => {
              setFilter(e.currentTarget.value as typeof filter);
              setOffset(0);
            }}
          >
            <option value="all">all trials</option>
            <option value="feasible">feasible</option>
            <option value="infeasible">infeasible</option>
          </select>
        </div>
      </div>
      <div class="table-wrap">
        <table>
          <thead>
            <tr>
              <th scope="col">#</th>
              <th scope="col">Parameters</th>
              <th scope="col">Feasible</th>
              <th scope="col">T [s]</th>
              <th scope="col">Simulations</th>
              <th scope="col">Oracle</th>
            </tr>
          </thead>
          <tbody>
            {page.map((t) => (
              <tr key={t.index}>
                <td data-label="#">{t.index}</td>
                <td data-label="Parameters">{paramsText(t.params)}</td>
                <td data-label="Feasible">{t.feasible ? 'yes' : `no (${t.failed_points} failing)`}</td>
                <td data-label="T [s]">{fmt(t.time)}</td>
                <td data-label="Simulations">{t.simulations}</td>
                <td data-label="Oracle">{t.oracle}</td>
              </tr>
            ))}
            {page.length === 0 && (
              <tr>
                <td colSpan={6} class="empty">
                  No trials yet.
                </td>
              </tr>
            )}
          </tbody>
        </table>
      </div>
      <div class="pager">
        <button type="button" class="secondary" disabled={offset === 0} onClick={() => setOffset(Math.max(0, offset - size))}>
          ← Previous
        </button>
        <span>
          {shown.length ? offset + 1 : 0}–{Math.min(offset + size, shown.length)} of {shown.length}
        </span>
        <button type="button" class="secondary" disabled={offset + size >= shown.length} onClick={() => setOffset(offset + size)}>
          Next →
        </button>
      </div>
    </div>
  );
}

/** Which parameter an axis of the scatter plots. */
function AxisSelect({ id, label, names, value, onChange }: { id: string; label: string; names: string[]; value: string; onChange: (name: string) => void }) {
  return (
    <div class="field inline">
      <label for={id}>{label}</label>
      <select id={id} value={value} onChange={(e) => onChange(e.currentTarget.value)}>
        {names.map((n) => (
          <option key={n}>{n}</option>
        ))}
      </select>
    </div>
  );
}

function ParamScatter({ trials, optimum }: { trials: Trial[]; optimum: Record<string, number> | null }) {
  const names = useMemo(() => {
    const s = new Set<string>();
    trials.forEach((t) => Object.keys(t.params).forEach((k) => s.add(k)));
    return [...s];
  }, [trials]);
  const [px, setPx] = useState<string | null>(null);
  const [py, setPy] = useState<string | null>(null);
  const x = px ?? names[0];
  const y = py ?? names[1] ?? names[0];
  if (!names.length) return <p>No trials yet.</p>;
  return (
    <>
      <div class="row">
        <AxisSelect id="param-x" label="Horizontal" names={names} value={x} onChange={setPx} />
        <AxisSelect id="param-y" label="Vertical" names={names} value={y} onChange={setPy} />
      </div>
      <PlotBox
        label={`Trials over ${x} and ${y}`}
        class="param-plot"
        deps={[trials, x, y, optimum]}
        render={(w) => paramPlot(trials, x, y, Math.min(w, 640), optimum)}
      />
    </>
  );
}

function OptimumPanel({ id, done, status }: { id: string; done: number; status: string }) {
  const units = useUnits();
  // Fetched once the search ends (and again if more trials arrive): computing R_g may take a moment.
  const ended = status !== 'queued' && status !== 'running';
  const opt = useGet<Optimum>(ended ? `/api/searches/${id}/optimum` : null, undefined, done);
  if (!ended) return <p>The optimal strategy's R_g is drawn when the search ends.</p>;
  if (opt.error) return <ErrorNote error={opt.error} />;
  if (!opt.data) return <Loading what="the optimal strategy" />;
  const o = opt.data;
  return (
    <>
      <dl class="facts optimum">
        <div class="wide">
          <dt>Optimal strategy</dt>
          <dd class="optimum-params">{paramsText(o.params)}</dd>
        </div>
        <div>
          <dt>T</dt>
          <dd>{fmt(o.time)} s</dd>
        </div>
        <div>
          <dt>Objective 1/T</dt>
          <dd>{fmt(1 / o.time)} 1/s</dd>
        </div>
        <div>
          <dt>Certified</dt>
          <dd>{o.certified ? 'yes' : 'no'}</dd>
        </div>
        <div>
          <dt>R_g</dt>
          <dd>
            {o.region.permissible} points
            {o.region.area !== undefined ? `, ${show('area', o.region.area, units)}` : ''}
          </dd>
        </div>
      </dl>
      <RegionFigure
        id={`opt-${id}`}
        result={o.region}
        geometry={o.geometry}
        goal={{ x: 0, y: 0, theta: 0 }}
        title="Optimal strategy: finger paths, R_a (dashed pink) and R_g"
        replay={false}
      />
    </>
  );
}

function BenchPanel({ job, onChanged }: { job: SearchJob; onChanged: () => void }) {
  const units = useUnits();
  const p: Proposal | null = job.awaiting_bench;
  const [fails, setFails] = useState<Set<number>>(new Set());
  const [msg, setMsg] = useState<string | null>(null);
  const [err, setErr] = useState<string | null>(null);
  useEffect(() => setFails(new Set()), [p?.trial_index]);
  const switchOracle = async (oracle: string) => {
    try {
      await post(`/api/searches/${job.id}/oracle`, { oracle });
      setErr(null);
      setMsg(`Trials are now answered by ${oracle === 'bench' ? 'the bench' : 'the simulator'}.`);
    } catch (e) {
      setErr(messageOf(e));
    }
    onChanged();
  };
  const submit = async (e: Event) => {
    e.preventDefault();
    if (!p) return;
    // Points are tried in order and the trial stops at the first failure.
    const first = p.points.findIndex((_, i) => fails.has(i));
    const tried = first === -1 ? p.points : p.points.slice(0, first + 1);
    const outcomes = tried.map((pt, i) => ({
      x: pt[0],
      y: pt[1],
      ...(pt.length > 2 ? { theta: pt[2] } : {}),
      success: !fails.has(i),
    }));
    try {
      await post(`/api/searches/${job.id}/bench-trials`, { trial_index: p.trial_index, outcomes });
      setErr(null);
      setMsg(`Trial ${p.trial_index} recorded.`);
    } catch (e2) {
      setErr(messageOf(e2));
    }
    onChanged();
  };
  const live = job.status === 'queued' || job.status === 'running';
  return (
    <section class="card" aria-labelledby="bench-h">
      <h2 id="bench-h">Bench trials (ask/tell)</h2>
      <p>
        Trials answered by <strong>{job.oracle}</strong>.{' '}
        {live && (
          <button type="button" class="secondary small" onClick={() => switchOracle(job.oracle === 'bench' ? 'simulation' : 'bench')}>
            Hand the rest to {job.oracle === 'bench' ? 'the simulator' : 'the bench'}
          </button>
        )}
      </p>
      {p ? (
        <form onSubmit={submit} aria-label="Bench outcomes">
          <p class="proposal">
            Proposal for trial <strong>{p.trial_index}</strong>: {paramsText(p.params)}; T = {fmt(p.time)} s. Try these R_a
            points in order and stop at the first failure; tick the points that failed.
          </p>
          <ol class="bench-points">
            {p.points.map((pt, i) => (
              <li key={i}>
                <label>
                  <input
                    type="checkbox"
                    checked={fails.has(i)}
                    onChange={(e) => {
                      const next = new Set(fails);
                      if (e.currentTarget.checked) next.add(i);
                      else next.delete(i);
                      setFails(next);
                    }}
                  />{' '}
                  failed at x = {show('length', pt[0], units)}, y = {show('length', pt[1], units)}
                  {pt.length > 2 ? `, θ = ${show('angle', pt[2], units)}` : ''}
                </label>
              </li>
            ))}
          </ol>
          <button type="submit">Record trial {p.trial_index}</button>
        </form>
      ) : (
        <p>{live ? 'No proposal waiting right now.' : 'The search has ended.'}</p>
      )}
      {msg && <p role="status">{msg}</p>}
      {err && (
        <p class="error-note" role="alert">
          {err}
        </p>
      )}
    </section>
  );
}

/** The simulations of a search's trials (its `evaluations` add the tie-breaking R_g regions). */
function trialSimulations(trials: { simulations: number }[]): number {
  return trials.reduce((sum, t) => sum + t.simulations, 0);
}

export function SearchPage({ id }: { id: string }) {
  useUnits();
  const job = usePolledJob<SearchJob>(`/api/searches/${id}`);
  const j = job.data;
  const { trials, error: trialsError } = useTrials(id, j?.progress.done ?? -1);
  if (!j) return <Loading what="the search" error={job.error} />;
  const best = j.result?.optimum?.params ?? j.progress.best?.params ?? null;
  return (
    <>
      <h1>Search {j.name || shortId(j.id)}</h1>
      <div class="two-col">
        <section class="card" aria-labelledby="sj-h">
          <h2 id="sj-h">Job</h2>
          <JobProgress kind="searches" job={j} perSecond={job.perSecond} onChanged={job.reload} unit="trials" />
          {j.result && (
            <dl class="facts">
              <div>
                <dt>Method</dt>
                <dd>{j.result.method}</dd>
              </div>
              <div>
                <dt>Trials to optimum</dt>
                <dd class="trials-to-optimum">{j.result.trials_to_optimum ?? '—'}</dd>
              </div>
              <div class="wide">
                <dt>Simulations in all</dt>
                <dd class="simulations-breakdown">
                  {j.result.evaluations.toLocaleString()}: {trialSimulations(j.result.trials).toLocaleString()} in trials
                  (drawn against trial below)
                  {j.result.evaluations > trialSimulations(j.result.trials)
                    ? `, ${(j.result.evaluations - trialSimulations(j.result.trials)).toLocaleString()} in the tie-breaking R_g regions`
                    : ''}
                </dd>
              </div>
              <div>
                <dt>Ties</dt>
                <dd>{j.result.ties.length}</dd>
              </div>
              {j.result.certificate && (
                <div class="wide">
                  <dt>Optimum's R_a ⊆ R_g after certification</dt>
                  <dd class="certified-coverage">
                    {j.result.certificate.ra_covered ? 'yes' : `no (${j.result.certificate.ra_failures.length} points fail)`};{' '}
                    {j.result.certificate.permissible} of {j.result.certificate.total} points permissible
                  </dd>
                </div>
              )}
              {j.result.certificate && <CertificateFacts c={j.result.certificate.region} />}
            </dl>
          )}
          <Exports
            links={[
              { href: `/api/searches/${j.id}/trials.csv`, label: 'Trials CSV' },
              { href: `/api/searches/${j.id}/plot`, label: 'Fig. 16 SVG' },
              ...(best ? [{ href: `/api/searches/${j.id}/strategy-plot`, label: 'Fig. 17 SVG' }] : []),
            ]}
          />
        </section>
        {(j.oracle === 'bench' || j.awaiting_bench) && <BenchPanel job={j} onChanged={job.reload} />}
        <section class="card" aria-labelledby="obj-h">
          <h2 id="obj-h">Objective and simulations against trial (Fig. 16)</h2>
          <ErrorNote error={trialsError} />
          {trials.length ? (
            <div class="plot-pair">
              <PlotBox label="Objective against trial" class="objective-plot" deps={[trials]} render={(w) => objectivePlot(trials, w)} />
              <PlotBox label="Simulations against trial" class="simulations-plot" deps={[trials]} render={(w) => simulationsPlot(trials, w)} />
            </div>
          ) : (
            <p>No trials yet.</p>
          )}
        </section>
        <section class="card" aria-labelledby="ps-h">
          <h2 id="ps-h">Feasible and infeasible trials in parameter space</h2>
          <ParamScatter trials={trials} optimum={best} />
        </section>
        <section class="card" aria-labelledby="opt-h">
          <h2 id="opt-h">Optimal strategy (Fig. 17)</h2>
          <OptimumPanel id={j.id} done={j.progress.done} status={j.status} />
        </section>
        <section class="card" aria-labelledby="tr-h">
          <h2 id="tr-h">Trials</h2>
          <TrialsTable trials={trials} />
        </section>
      </div>
      <details class="card">
        <summary>SearchSpec JSON</summary>
        <pre class="json">{JSON.stringify(j.spec, null, 2)}</pre>
        <p class="hint">
          Created {when(j.created_at)}; finished {when(j.finished_at)}.
        </p>
      </details>
    </>
  );
}
