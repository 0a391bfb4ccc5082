// Region jobs: the launch form and list, and the region view of Figs. 9 and 11 with hover, click to
// replay, a theta-slice selector, exports and the job's live progress.

import { useMemo, useState } from 'preact/hooks';
import { Exports, Loading, PlotBox, shortId, when } from '../components/common';
import { LaunchCard } from '../components/DocumentForm';
import { NamedForm, SelectField, TextField, SupportFields, num, useSupport } from '../components/form';
import { JobProgress } from '../components/JobProgress';
import { JobList } from '../components/ListView';
import { Replay, type ReplayPose } from '../components/Replay';
import { SpecField } from '../components/SpecSelect';
import { useGet, usePolledJob } from '../hooks';
import type * as Plot from '@observablehq/plot';
import { type Cell, dataPoint, layerCount, layerTheta, nearestCell, regionPlot } from '../plots';
import type { Certificate, Geometry, Pose, RegionJob, RegionListItem, RegionResult } from '../types';
import { type Units, getUnits, label as ul, show, siOf, unitOf, useQuantity, useUnitText, useUnits } from '../units';

function RegionForm({ onCreated }: { onCreated: (id: string) => void }) {
  const [objectId, setObjectId] = useState('');
  const [handId, setHandId] = useState('');
  const [raId, setRaId] = useState('');
  const units = useUnits();
  // Table I's lattice window, at 1 mm.
  const [xMin, setXMin] = useQuantity('length', -0.03);
  const [xMax, setXMax] = useQuantity('length', 0.03);
  const [yMin, setYMin] = useQuantity('length', -0.03);
  const [yMax, setYMax] = useQuantity('length', 0.03);
  const [step, setStep] = useQuantity('length', 0.001);
  const [thetaMin, setThetaMin] = useUnitText(['angle'], '');
  const [thetaMax, setThetaMax] = useUnitText(['angle'], '');
  const [thetaStep, setThetaStep] = useUnitText(['angle'], '');
  const [dt, setDt] = useState('0.001');
  const [method, setMethod] = useState<'full' | 'adaptive'>('full');
  const [certify, setCertify] = useState<'no' | 'yes'>('no');
  const support = useSupport();
  const L = unitOf('length', units);
  const A = unitOf('angle', units);
  const build = () => {
    const len = (t: string) => siOf('length', t);
    const grid: Record<string, unknown> = { x: [len(xMin), len(xMax)], y: [len(yMin), len(yMax)], step: len(step) };
    if (thetaMin.trim() || thetaMax.trim() || thetaStep.trim()) {
      grid.theta = [siOf('angle', thetaMin), siOf('angle', thetaMax)];
      grid.theta_step = siOf('angle', thetaStep);
    }
    const body: Record<string, unknown> = {
      object_id: objectId || null,
      hand_id: handId || null,
      grid,
      dt: num(dt),
    };
    if (raId) body.ra_id = raId;
    const sup = support.build();
    if (sup) body.support = sup;
    if (method === 'adaptive') body.evaluation = { method: 'adaptive' };
    if (certify === 'yes') body.certify = true;
    return body;
  };
  return (
    <NamedForm
      path="/api/regions"
      label="New region job"
      heading="Map a permissible region R_g"
      submitLabel="Launch region job"
      build={build}
      onSent={(job: { id: string }) => onCreated(job.id)}
    >
      <SpecField label="Object" pointer={['/object_id', '/object']} deep path="/api/objects" value={objectId} onChange={setObjectId} />
      <SpecField label="Hand (fingers and motion)" pointer={['/hand_id', '/fingers', '/motion']} deep path="/api/hands" value={handId} onChange={setHandId} />
      <SpecField label="Error region R_a (optional)" pointer={['/ra_id', '/ra']} deep path="/api/error-regions" value={raId} onChange={setRaId} optional="none" />
      <fieldset>
        <legend>Lattice of initial poses [{L}]</legend>
        <div class="row">
          <TextField label={`x min [${L}]`} pointer={['/grid/x', '/grid/x/0']} inputMode="decimal" value={xMin} onInput={setXMin} />
          <TextField label={`x max [${L}]`} pointer="/grid/x/1" inputMode="decimal" value={xMax} onInput={setXMax} />
          <TextField label={`y min [${L}]`} pointer={['/grid/y', '/grid/y/0']} inputMode="decimal" value={yMin} onInput={setYMin} />
          <TextField label={`y max [${L}]`} pointer="/grid/y/1" inputMode="decimal" value={yMax} onInput={setYMax} />
        </div>
        <div class="row">
          <TextField label={`step [${L}]`} pointer="/grid/step" inputMode="decimal" value={step} onInput={setStep} />
          <TextField label="dt [s]" pointer="/dt" inputMode="decimal" value={dt} onInput={setDt} />
          <SelectField
            label="Evaluation"
            pointer="/evaluation"
            deep
            value={method}
            onChange={setMethod}
            options={{ full: 'full lattice', adaptive: 'adaptive (refine where outcomes differ)' }}
          />
          <SelectField
            label="Certify the time step"
            pointer="/certify"
            value={certify}
            onChange={setCertify}
            options={{ no: 'no', yes: 'yes (re-simulate R_g’s boundary and R_a at dt/2, dt/4, …)' }}
          />
        </div>
        <div class="row">
          <TextField
            label={`θ min [${A}] (3-D, optional)`}
            pointer={['/grid/theta', '/grid/theta/0']}
            inputMode="decimal"
            value={thetaMin}
            onInput={setThetaMin}
          />
          <TextField label={`θ max [${A}]`} pointer="/grid/theta/1" inputMode="decimal" value={thetaMax} onInput={setThetaMax} />
          <TextField label={`θ step [${A}]`} pointer="/grid/theta_step" inputMode="decimal" value={thetaStep} onInput={setThetaStep} />
        </div>
      </fieldset>
      <SupportFields s={support} />
    </NamedForm>
  );
}

/** R_g's area (2-D) or volume (3-D) in the chosen units. */
export function measureText(r: { area?: number; volume?: number }, u: Units = getUnits()): string {
  return r.volume !== undefined ? show('volume', r.volume, u) : show('area', r.area, u);
}

/** The lattice of a region result: `121 × 121 at 0.5 mm` (× layers at a θ step for 3-D). */
export function latticeText(r: RegionResult, u: Units = getUnits()): string {
  // List items leave the cells out: the layer count is `ntheta` there.
  const count = r.ntheta ?? r.layers?.length;
  const layers = count ? ` × ${count} at ${show('angle', r.theta_step ?? 0, u)}` : '';
  return `${r.grid.nx} × ${r.grid.ny} at ${show('length', r.grid.step, u)}${layers}`;
}

/** A time-step certificate in one line: what was re-simulated, what changed, the step they agreed at. */
export function certificateText(c: Certificate): string {
  const parts = [
    `${c.checked} points re-simulated at dt/2 (${c.boundary} on the boundary, ${c.ra} in R_a)`,
    `${c.changed} changed`,
  ];
  if (c.unconverged) parts.push(`${c.unconverged} never agreed by dt/${2 ** c.max_halvings}`);
  parts.push(`agreed by dt = ${c.agreed_dt.toExponential(3)} s`);
  if (!c.settled) parts.push(`${c.unchecked} boundary cells left unchecked`);
  return parts.join(', ');
}

/** The certificate's badge and line, changed cells listed (ringed on the figure). */
export function CertificateFacts({ c }: { c: Certificate }) {
  const units = useUnits();
  const ok = c.changed === 0 && c.unconverged === 0 && c.settled;
  return (
    <div class="wide certificate">
      <dt>Time step</dt>
      <dd>
        <span class={`badge ${ok ? 'ok' : 'warn'}`}>{ok ? 'certified, nothing changed' : c.unconverged || !c.settled ? 'not fully converged' : 'certified, corrected'}</span>{' '}
        <span class="certificate-line">{certificateText(c)}</span>
        {c.changes.length > 0 && (
          <details>
            <summary>{c.changes.length} cells ringed on the figure</summary>
            <ul class="certificate-changes">
              {c.changes.map((ch) => (
                <li>
                  ({show('length', ch.x, units)}, {show('length', ch.y, units)}
                  {ch.theta !== undefined ? `, ${show('angle', ch.theta, units)}` : ''}): {ch.before} → {ch.after}
                  {ch.agreed ? ` at dt = ${ch.dt.toExponential(3)} s` : ' (never agreed)'}
                </li>
              ))}
            </ul>
          </details>
        )}
      </dd>
    </div>
  );
}

export function regionSummary(
  r: { permissible: number; total: number; area?: number; volume?: number } | null,
  u: Units = getUnits(),
): string {
  if (!r) return '—';
  return `${r.permissible} / ${r.total} permissible, ${measureText(r, u)}`;
}

export function RegionsPage() {
  return (
    <>
      <h1>Permissible regions R_g</h1>
      <div class="two-col">
        <LaunchCard kind="regions" label="How to describe the region job" submitLabel="Launch region job" form={RegionForm} />
        <JobList<RegionListItem>
          title="Region jobs"
          kind="regions"
          label="Job"
          columns={[
            { label: 'Progress', cell: (j) => `${j.progress.done} / ${j.progress.total}` },
            { label: 'Result', cell: (j) => regionSummary(j.result) },
          ]}
        />
      </div>
    </>
  );
}

/** The goal pose of a job's spec (default the origin). */
export function goalOf(spec: Record<string, unknown>): Pose {
  const g = spec.goal_pose as Partial<Pose> | undefined;
  return { x: g?.x ?? 0, y: g?.y ?? 0, theta: g?.theta ?? 0 };
}

/** The region figure with hover and click-to-replay (and a keyboard form for the same). */
export function RegionFigure({
  id,
  result,
  geometry,
  goal,
  title,
  replay = true,
}: {
  id: string;
  result: RegionResult;
  geometry: Geometry | null;
  goal: Pose;
  title?: string;
  replay?: boolean;
}) {
  const layers = layerCount(result);
  const [layer, setLayer] = useState(() => {
    // Start at theta = 0 where there is one.
    if (!result.layers || !result.theta_step) return 0;
    return Math.max(0, Math.min(layers - 1, Math.round(-(result.theta0 ?? 0) / result.theta_step)));
  });
  const [hover, setHover] = useState<Cell | null>(null);
  const [pose, setPose] = useState<ReplayPose | null>(null);
  const [kx, setKx] = useState('');
  const [ky, setKy] = useState('');
  const units = useUnits();
  const theta = layerTheta(result, layer);
  const onPlot = (el: Element) => {
    const plot = el as Element & Plot.Plot & { value: Cell | null };
    el.addEventListener('input', () => setHover(plot.value ?? null));
    if (replay) {
      // The cell under the click (not the tip's value: a click also toggles the tip's stickiness).
      el.addEventListener('click', (ev) => {
        const p = dataPoint(plot, ev as MouseEvent);
        const c = p && nearestCell(result, layer, p.x, p.y);
        if (c) {
          setHover(c);
          setPose({ x: c.xm, y: c.ym, theta });
        }
      });
    }
  };
  const counts = useMemo(() => {
    const rows = result.layers ? result.layers[layer] : result.rows ?? [];
    const n: Record<string, number> = {};
    for (const r of rows) for (const ch of r) n[ch] = (n[ch] ?? 0) + 1;
    return n;
  }, [result, layer]);
  return (
    <div class="region-figure">
      {layers > 1 && (
        <div class="field inline theta-slice">
          <label for={`theta-${id}`}>θ slice</label>
          <input
            id={`theta-${id}`}
            type="range"
            min={0}
            max={layers - 1}
            step={1}
            value={layer}
            onInput={(e) => setLayer(Number(e.currentTarget.value))}
            aria-valuetext={`θ = ${show('angle', theta, units)}`}
          />
          <output for={`theta-${id}`}>
            θ = {show('angle', theta, units)} (layer {layer + 1} of {layers})
          </output>
        </div>
      )}
      <PlotBox
        label={title ?? 'Permissible region'}
        class={`region-plot ${replay ? 'clickable' : ''}`}
        deps={[result, geometry, layer]}
        onPlot={onPlot}
        render={(width) => regionPlot({ result, geometry, layer, width: Math.min(width, 720), interactive: true, title })}
      />
      <p class="hover-readout" aria-live="polite">
        {hover ? (
          <>
            Cell at x = {show('length', hover.xm, units)}, y = {show('length', hover.ym, units)}: <strong class={`outcome-${hover.outcome}`}>{hover.outcome}</strong>
            {replay && ' — click to replay this grasp'}
          </>
        ) : (
          <>
            {Object.entries(counts)
              .map(([k, v]) => `${k}: ${v}`)
              .join(' · ')}
            {replay && ' — hover a cell for its outcome, click it to replay the grasp'}
          </>
        )}
      </p>
      {replay && (
        <form
          class="replay-form row"
          aria-label="Replay a grasp from a pose"
          onSubmit={(e) => {
            e.preventDefault();
            const x = siOf('length', kx, units);
            const y = siOf('length', ky, units);
            if (Number.isFinite(x) && Number.isFinite(y) && kx !== '' && ky !== '') setPose({ x, y, theta });
          }}
        >
          <div class="field inline">
            <label for={`rx-${id}`}>{ul('x', 'length', units)}</label>
            <input id={`rx-${id}`} inputMode="decimal" value={kx} onInput={(e) => setKx(e.currentTarget.value)} />
          </div>
          <div class="field inline">
            <label for={`ry-${id}`}>{ul('y', 'length', units)}</label>
            <input id={`ry-${id}`} inputMode="decimal" value={ky} onInput={(e) => setKy(e.currentTarget.value)} />
          </div>
          <button type="submit" class="secondary">
            Replay grasp
          </button>
        </form>
      )}
      {replay && pose && geometry && <Replay regionId={id} pose={pose} geometry={geometry} goal={goal} result={result} />}
    </div>
  );
}

export function RegionPage({ id }: { id: string }) {
  const job = usePolledJob<RegionJob>(`/api/regions/${id}`);
  const geometry = useGet<Geometry>(`/api/regions/${id}/geometry`);
  useUnits();
  const j = job.data;
  if (!j) return <Loading what="the region job" error={job.error} />;
  const r = j.result;
  return (
    <>
      <h1>Region {j.name || shortId(j.id)}</h1>
      <div class="two-col wide-left">
        <section class="card" aria-labelledby="rg-h">
          <h2 id="rg-h">R_g {r?.layers ? '(x, y, θ)' : '(x, y)'}</h2>
          {r ? (
            <RegionFigure id={j.id} result={r} geometry={geometry.data} goal={goalOf(j.spec)} />
          ) : (
            <p>The cells appear when the job completes.</p>
          )}
        </section>
        <div class="stack">
          <section class="card" aria-labelledby="job-h">
            <h2 id="job-h">Job</h2>
            <JobProgress kind="regions" job={j} perSecond={job.perSecond} onChanged={job.reload} unit="lattice points" />
            {r && (
              <dl class="facts">
                <div>
                  <dt>Permissible points</dt>
                  <dd class="permissible">
                    {r.permissible} of {r.total}
                  </dd>
                </div>
                <div>
                  <dt>{r.volume !== undefined ? 'Volume' : 'Area'}</dt>
                  <dd class="measure">{measureText(r)}</dd>
                </div>
                <div>
                  <dt>R_a ⊆ R_g</dt>
                  <dd>{r.ra_covered === null ? 'no R_a' : r.ra_covered ? 'yes' : `no (${r.ra_failures.length} points fail)`}</dd>
                </div>
                <div>
                  <dt>Lattice</dt>
                  <dd class="lattice">{latticeText(r)}</dd>
                </div>
                {r.certificate && <CertificateFacts c={r.certificate} />}
              </dl>
            )}
            <Exports
              links={[
                ...(r
                  ? [
                      { href: `/api/regions/${j.id}/cells.csv`, label: 'Cells CSV' },
                      { href: `/api/regions/${j.id}/plot`, label: 'Plot SVG' },
                      { href: `/api/regions/${j.id}/plot?format=png`, label: 'Plot PNG' },
                    ]
                  : []),
              ]}
            />
            {r && (
              <p>
                <a href={`/verifications?region_id=${j.id}`}>Verify on the bench →</a> ·{' '}
                <a href={`/compare?a=${j.id}`}>Compare with… →</a>
              </p>
            )}
          </section>
          <section class="card">
            <h2>Specification</h2>
            <details>
              <summary>RegionSpec JSON</summary>
              <pre class="json">{JSON.stringify(j.spec, null, 2)}</pre>
            </details>
            <p class="hint">Created {when(j.created_at)}; finished {when(j.finished_at)}.</p>
          </section>
        </div>
      </div>
    </>
  );
}
