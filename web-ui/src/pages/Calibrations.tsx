// Calibration of the fingertip friction mu_c from bench trials: start a calibration from a
// stored verification, follow it, and read the result: the profile likelihood with its confidence set,
// the summary, the agreement before and after, the bench points over R_g before (the verification's
// region) and after (a region job of the same spec at the estimate), and apply it as a calibrated hand.

import { useLocation } from 'preact-iso';
import { useEffect, useState } from 'preact/hooks';
import { messageOf, post } from '../api';
import { ErrorNote, Exports, Loading, PlotBox, StatusBadge, fmt, pct, shortId } from '../components/common';
import { Field, Form, TextField, formatFriction, num } from '../components/form';
import { JobProgress } from '../components/JobProgress';
import { JobList } from '../components/ListView';
import { SpecField } from '../components/SpecSelect';
import { useGet, usePolledJob } from '../hooks';
import { CALIBRATION_COLORS, benchPlot, chiSquared1, profilePlot } from '../plots';
import type {
  AgreementCounts,
  AppliedCalibration,
  CalibrationJob,
  CalibrationResult,
  CalibrationSpec,
  CheckedOutcome,
  Geometry,
  RegionJob,
  RegionResult,
  Verification,
} from '../types';

/** A verification in a picker: its name and its stats, not its id. */
function describeVerification(v: { id: string; name: string; [k: string]: unknown }): string {
  const a = (v as unknown as Verification).agreement;
  const name = v.name || `unnamed ${shortId(v.id)}`;
  return a ? `${name} — ${a.points} poses, accuracy ${pct(a.accuracy)}, IoU ${pct(a.iou)}` : name;
}

function StartForm({ initialVerification }: { initialVerification: string }) {
  const { route } = useLocation();
  const [name, setName] = useState('');
  const [verificationId, setVerificationId] = useState(initialVerification);
  const [fingertip, setFingertip] = useState('');
  const [min, setMin] = useState('0');
  const [max, setMax] = useState('1');
  const [steps, setSteps] = useState('41');
  const [level, setLevel] = useState('0.95');
  const chosen = useGet<Verification>(verificationId ? `/api/verifications/${verificationId}` : null);
  const labels = new Map<string, number>();
  for (const o of chosen.data?.outcomes ?? []) if (o.fingertip) labels.set(o.fingertip, (labels.get(o.fingertip) ?? 0) + 1);
  useEffect(() => setFingertip(''), [verificationId]);
  const submit = async () => {
    if (!verificationId) throw new Error('Choose the verification whose trials to fit.');
    const body: Record<string, unknown> = {
      verification_id: verificationId,
      fit: { finger_friction: { min: num(min), max: num(max), ...(steps.trim() ? { steps: num(steps) } : {}) } },
      ...(level.trim() ? { level: num(level) } : {}),
      ...(fingertip ? { fingertip } : {}),
      ...(name.trim() ? { name: name.trim() } : {}),
    };
    const job = await post<{ id: string }>('/api/calibrations', body);
    route(`/calibrations/${job.id}`);
  };
  return (
    <section class="card">
      <Form label="New calibration" submitLabel="Start calibration" onSubmit={submit}>
        <h2>Calibrate μ_c from bench trials</h2>
        <p class="hint">
          Fits the fingertip friction μ_c that best explains a verification's outcomes, with a label-noise term, and tells how
          sure that is (profile likelihood).
        </p>
        <TextField label="Name" pointer="/name" placeholder="optional" value={name} onInput={setName} />
        <SpecField
          label="Verification"
          pointer={['/verification_id', '/bench']}
          hint="Its region's setup (object, fingers, motion, support) is the model fitted."
          path="/api/verifications"
          value={verificationId}
          onChange={setVerificationId}
          describe={describeVerification}
        />
        <Field label="Fingertip label" pointer="/fingertip" hint={labels.size ? 'Fit only the outcomes with this label.' : 'This verification labels no fingertips: all its outcomes are fitted.'}>
          {(a) => (
            <select {...a} value={fingertip} onChange={(e) => setFingertip(e.currentTarget.value)} disabled={!labels.size}>
              <option value="">all outcomes{chosen.data ? ` (${chosen.data.outcomes?.length ?? chosen.data.agreement.points})` : ''}</option>
              {[...labels].map(([l, n]) => (
                <option key={l} value={l}>
                  {l} ({n})
                </option>
              ))}
            </select>
          )}
        </Field>
        <fieldset class="row cal-range">
          <legend>Range of μ_c</legend>
          <TextField label="μ_c min" pointer="/fit/finger_friction/min" inputMode="decimal" value={min} onInput={setMin} />
          <TextField label="μ_c max" pointer="/fit/finger_friction/max" inputMode="decimal" value={max} onInput={setMax} />
          <TextField label="steps" pointer="/fit/finger_friction/steps" inputMode="numeric" value={steps} onInput={setSteps} />
        </fieldset>
        <TextField
          label="Confidence level"
          pointer="/level"
          hint="Between 0.5 and 0.9999; the set is where 2 (L_max − L) ≤ χ²₁(level)."
          inputMode="decimal"
          value={level}
          onInput={setLevel}
        />
      </Form>
    </section>
  );
}

const setText = (sets: [number, number][]) => sets.map(([a, b]) => `[${fmt(a)}, ${fmt(b)}]`).join(' ∪ ');

export function CalibrationsPage() {
  const { query } = useLocation();
  return (
    <>
      <h1>Calibration</h1>
      <div class="two-col">
        <StartForm initialVerification={query.verification_id ?? ''} />
        <JobList<CalibrationJob>
          title="Calibrations"
          kind="calibrations"
          label="Calibration"
          columns={[
            { label: 'μ_c', cell: (c) => (c.result ? fmt(c.result.parameters.finger_friction) : '—') },
            {
              label: 'Confidence set',
              cell: (c) =>
                c.result ? `${setText(c.result.confidence.sets.finger_friction)} (${c.result.confidence.level * 100} %)` : '—',
            },
          ]}
        />
      </div>
    </>
  );
}

/** A number shown rounded, with its exact value in data-value (what the e2e test reads). */
function N({ v, class: cls, digits = 4 }: { v: number | null; class?: string; digits?: number }) {
  return (
    <span class={cls} data-value={v === null ? '' : String(v)}>
      {fmt(v, digits)}
    </span>
  );
}

function Summary({ r, before }: { r: CalibrationResult; before: string }) {
  const identified = r.identified.finger_friction;
  return (
    <dl class="facts cal-summary">
      <div>
        <dt>Estimate μ_c</dt>
        <dd class="cal-estimate-dd">
          <N v={r.parameters.finger_friction} class="cal-estimate" />
        </dd>
      </div>
      <div>
        <dt>Confidence set ({(r.confidence.level * 100).toFixed(r.confidence.level * 100 >= 99.5 ? 2 : 0)} %)</dt>
        <dd class="cal-set" data-sets={JSON.stringify(r.confidence.sets.finger_friction)}>
          {setText(r.confidence.sets.finger_friction)}
        </dd>
      </div>
      <div>
        <dt>Level</dt>
        <dd>
          <N v={r.confidence.level} class="cal-level" />
        </dd>
      </div>
      <div>
        <dt>Label noise ε</dt>
        <dd>
          <N v={r.label_noise} class="cal-noise" digits={3} />
        </dd>
      </div>
      <div class="wide">
        <dt>Identified</dt>
        <dd class={`cal-identified ${identified ? 'yes' : 'no'}`}>
          {identified ? 'yes: the set is narrow against the fitted range' : 'not identified: the trials do not pin μ_c down'}
        </dd>
      </div>
      <div>
        <dt>Cross-validated accuracy{r.cross_validation.folds > 1 ? ` (${r.cross_validation.folds} folds)` : ''}</dt>
        <dd class="cal-cv" data-value={r.cross_validation.accuracy ?? ''}>
          {r.cross_validation.accuracy === null ? 'no folds' : pct(r.cross_validation.accuracy)}
        </dd>
      </div>
      <div>
        <dt>Model before</dt>
        <dd class="cal-before">μ_c = {before}</dd>
      </div>
      <div>
        <dt>Trials</dt>
        <dd class="cal-trials">
          {r.trials}
          {r.contradictory ? ` (${r.contradictory} contradictory)` : ''}
        </dd>
      </div>
      <div>
        <dt>Simulations</dt>
        <dd class="cal-simulations">{r.simulations.toLocaleString()}</dd>
      </div>
    </dl>
  );
}

const METRICS: { key: keyof AgreementCounts; label: string; title?: string; rate?: boolean }[] = [
  { key: 'accuracy', label: 'Accuracy', rate: true },
  { key: 'iou', label: 'IoU', rate: true },
  { key: 'true_positive', label: 'TP', title: 'predicted permissible, observed success' },
  { key: 'false_positive', label: 'FP', title: 'predicted permissible, observed failure' },
  { key: 'true_negative', label: 'TN', title: 'predicted not permissible, observed failure' },
  { key: 'false_negative', label: 'FN', title: 'predicted not permissible, observed success' },
  { key: 'precision', label: 'Precision', rate: true },
  { key: 'recall', label: 'Recall', rate: true },
  { key: 'compared', label: 'Compared' },
  { key: 'excluded', label: 'Excluded', title: 'interference at t = 0' },
];

function BeforeAfterTable({ before, after, muBefore, muAfter }: { before: AgreementCounts; after: AgreementCounts; muBefore: string; muAfter: number }) {
  return (
    <div class="table-scroll">
      <table class="cal-agreement">
        <caption>The model (predicted) against the trials (observed)</caption>
        <thead>
          <tr>
            <td />
            <th scope="col">before (μ_c = {muBefore})</th>
            <th scope="col">after (μ_c = {fmt(muAfter)})</th>
          </tr>
        </thead>
        <tbody>
          {METRICS.map((m) => {
            const show = (a: AgreementCounts) => (m.rate ? pct(a[m.key]) : String(a[m.key]));
            const better = m.rate && after[m.key] > before[m.key];
            return (
              <tr key={m.key} data-metric={m.key}>
                <th scope="row">
                  {m.title ? <abbr title={m.title}>{m.label}</abbr> : m.label}
                  {m.title && <span class="metric-note"> {m.title}</span>}
                </th>
                <td class="before" data-value={before[m.key]}>
                  {show(before)}
                </td>
                <td class={`after ${better ? 'better' : ''}`} data-value={after[m.key]}>
                  {show(after)}
                </td>
              </tr>
            );
          })}
        </tbody>
      </table>
    </div>
  );
}

/** The region result's verdict at a trial's pose, when the pose lies on its lattice. */
function cellAt(result: RegionResult, x: number, y: number, theta: number): string | null {
  const { x0, y0, step, nx, ny } = result.grid;
  const i = Math.round((x - x0) / step);
  const k = Math.round((y - y0) / step);
  const tol = step * 1e-3;
  if (i < 0 || i >= nx || k < 0 || k >= ny || Math.abs(x0 + i * step - x) > tol || Math.abs(y0 + k * step - y) > tol) return null;
  let rows = result.rows ?? [];
  if (result.layers) {
    const m = result.theta_step ? Math.round((theta - (result.theta0 ?? 0)) / result.theta_step) : 0;
    if (m < 0 || m >= result.layers.length) return null;
    rows = result.layers[m];
  }
  return rows[k]?.[i] ?? null;
}

/** The trials judged by a region's lattice: agrees, disagrees, or excluded (interference, off the lattice). */
function judged(bench: CalibrationSpec['bench'], result: RegionResult): { outcomes: CheckedOutcome[]; off: number } {
  let off = 0;
  const outcomes = (bench ?? []).map((t) => {
    const theta = t.theta ?? 0;
    const letter = cellAt(result, t.x, t.y, theta);
    if (letter === null) off++;
    return {
      x: t.x,
      y: t.y,
      theta,
      success: t.success,
      fingertip: '',
      notes: '',
      simulated: letter ?? 'off the lattice',
      on_lattice: letter !== null,
      agrees: letter === null || letter === 'I' ? null : (letter === 'G') === t.success,
      model: '',
    } satisfies CheckedOutcome;
  });
  return { outcomes, off };
}

function boundaryOf(r: RegionResult | null | undefined) {
  return r?.boundary ?? r?.boundaries?.[0] ?? [];
}

function BenchPanel({
  result,
  bench,
  ra,
  title,
  label,
  cls,
}: {
  result: RegionResult;
  bench: CalibrationSpec['bench'];
  ra?: Geometry['ra'];
  title: string;
  label: string;
  cls: string;
}) {
  const { outcomes, off } = judged(bench, result);
  const agree = outcomes.filter((o) => o.agrees === true).length;
  const compared = outcomes.filter((o) => o.agrees !== null).length;
  return (
    <div class={`cal-panel ${cls}`}>
      <PlotBox
        label={label}
        class="bench-plot"
        deps={[result, bench, ra]}
        render={(w) => benchPlot({ outcomes, grid: result.grid, boundary: boundaryOf(result), ra, width: Math.min(w, 640), title })}
      />
      <p class="hint panel-count">
        {agree} of {compared} trials agree with this R_g{off ? `; ${off} off its lattice (grey)` : ''}.
      </p>
    </div>
  );
}

/** The R_g at the estimate: a region job of the verification's region spec with `fingers.friction` set. */
function AfterPanel({ regionJobId, bench, ra, mu }: { regionJobId: string; bench: CalibrationSpec['bench']; ra?: Geometry['ra']; mu: number }) {
  const job = usePolledJob<RegionJob>(`/api/regions/${regionJobId}`);
  const j = job.data;
  if (!j) return <Loading what="the calibrated region" error={job.error} />;
  if (j.status !== 'completed' || !j.result) {
    return (
      <div class="cal-panel after pending" aria-live="polite">
        <p>
          Mapping R_g at μ_c = {fmt(mu)}: <StatusBadge status={j.status} /> {j.progress.done} / {j.progress.total} cells (
          <a href={`/regions/${j.id}`}>region job {shortId(j.id)}</a>).
        </p>
        {j.error && <p class="error-note">{j.error}</p>}
      </div>
    );
  }
  return (
    <BenchPanel
      result={j.result}
      bench={bench}
      ra={ra}
      cls="after"
      title={`after: μ_c = ${fmt(mu)}`}
      label={`Bench trials over R_g at the estimate μ_c = ${fmt(mu)}`}
    />
  );
}

function BeforeAfterFigures({ job, index, verificationId }: { job: CalibrationJob; index: number; verificationId: string }) {
  const r = job.result as CalibrationResult;
  const mu = r.parameters.finger_friction;
  const group = job.spec!.groups[index];
  const v = useGet<Verification>(`/api/verifications/${verificationId}`);
  const regionId = v.data?.region_id ?? null;
  const region = useGet<RegionJob>(regionId ? `/api/regions/${regionId}` : null);
  const geometry = useGet<Geometry>(regionId ? `/api/regions/${regionId}/geometry` : null);
  const [afterId, setAfterId] = useState<string | null>(null);
  const [afterError, setAfterError] = useState<unknown>(null);
  const spec = region.data?.spec;
  useEffect(() => {
    if (!spec) return;
    // One region job per calibration and verification: the same key finds it again on every visit.
    const fingers = { ...(spec.fingers as Record<string, unknown>), friction: mu };
    const body = { ...spec, fingers, name: `${job.name || `calibration ${shortId(job.id)}`}: R_g at μ_c = ${fmt(mu)}` };
    post<{ id: string }>('/api/regions', body, { headers: { 'Idempotency-Key': `calibration-${job.id}-${index}` } })
      .then((a) => setAfterId(a.id))
      .catch(setAfterError);
  }, [spec, mu, job.id, index]);
  const before = group.fingers.friction === undefined ? '0' : formatFriction(group.fingers.friction);
  return (
    <div class="cal-figures">
      {v.data && (
        <p>
          Trials of <a href={`/verifications/${verificationId}`}>{v.data.name || shortId(verificationId)}</a>
          {region.data && (
            <>
              {' '}
              over region <a href={`/regions/${region.data.id}`}>{region.data.name || shortId(region.data.id)}</a>
            </>
          )}
          .
        </p>
      )}
      <ErrorNote error={v.error || region.error} />
      <div class="cal-panels">
        {region.data?.result ? (
          <BenchPanel
            result={region.data.result}
            bench={group.bench}
            ra={geometry.data?.ra}
            cls="before"
            title={`before: μ_c = ${before}`}
            label={`Bench trials over the verification's R_g (μ_c = ${before})`}
          />
        ) : (
          !region.error && <Loading what="the verification's region" />
        )}
        {afterId ? (
          <AfterPanel regionJobId={afterId} bench={group.bench} ra={geometry.data?.ra} mu={mu} />
        ) : afterError ? (
          <p class="error-note" role="alert">
            Could not map R_g at the estimate: {messageOf(afterError)}
          </p>
        ) : (
          region.data && <Loading what="the calibrated region" />
        )}
      </div>
    </div>
  );
}

function Apply({ id }: { id: string }) {
  const [name, setName] = useState('');
  const [applied, setApplied] = useState<AppliedCalibration | null>(null);
  const submit = async () => {
    const a = await post<AppliedCalibration>(`/api/calibrations/${id}/apply`, name.trim() ? { name: name.trim() } : {});
    setApplied(a);
  };
  return (
    <>
      <Form label="Apply the calibration" submitLabel="Apply: store the calibrated hand" onSubmit={submit}>
        <TextField
          label="Hand name"
          pointer="/name"
          hint="Default: “calibrated” and the fingertip label."
          placeholder="optional"
          value={name}
          onInput={setName}
        />
      </Form>
      {applied && (
        <p class="cal-applied" role="status">
          Stored hand <a href={`/specs?tab=hands`}>{applied.name}</a> with μ_c ={' '}
          <span class="applied-friction">{formatFriction(applied.hand.fingers.friction)}</span> (
          <a href={`/api/hands/${applied.hand_id}`} class="applied-link" target="_blank" rel="noopener">
            /api/hands/{shortId(applied.hand_id)}
          </a>
          ). Use it in a new <a href="/regions">region job</a> or <a href="/searches">search</a>.
        </p>
      )}
    </>
  );
}

function ResultView({ job }: { job: CalibrationJob }) {
  const r = job.result as CalibrationResult;
  const [zoom, setZoom] = useState(true);
  const [lo, hi] = r.confidence.finger_friction;
  const range = r.profile.length ? r.profile[r.profile.length - 1].finger_friction - r.profile[0].finger_friction : 1;
  // A narrow set (clean trials) is a spike over the whole range: look at it from close by.
  const [focus, setFocus] = useState(hi - lo < 0.1 * range);
  const groups = job.spec?.groups ?? [];
  const f = groups[0]?.fingers.friction;
  const before = f === undefined ? '0' : formatFriction(f);
  const beforeNumber = typeof f === 'number' ? f : f === undefined ? 0 : null;
  const threshold = chiSquared1(r.confidence.level);
  const C = CALIBRATION_COLORS;
  return (
    <>
      <div class="two-col wide-left">
        <section class="card" aria-labelledby="prof-h">
          <h2 id="prof-h">Profile likelihood</h2>
          <PlotBox
            label="Deviance 2 (L_max − L) against the fingertip friction, with the chi-squared threshold and the confidence set"
            class="profile-plot"
            deps={[r, zoom, focus, beforeNumber]}
            render={(w) => profilePlot({ result: r, width: w, before: beforeNumber, zoom, focus })}
          />
          <ul class="cal-legend" aria-label="Legend">
            <li>
              <span class="swatch line" style={{ background: C.profile }} /> deviance 2 (L_max − L)
            </li>
            <li>
              <span class="swatch dashed" style={{ borderColor: C.threshold }} /> χ²₁({r.confidence.level}) = {threshold.toFixed(2)}
            </li>
            <li>
              <span class="swatch band" style={{ background: C.set }} /> confidence set
            </li>
            <li>
              <span class="swatch ring" style={{ borderColor: C.estimate }} /> estimate
            </li>
            {beforeNumber !== null && (
              <li>
                <span class="swatch dashed" style={{ borderColor: C.before }} /> before
              </li>
            )}
          </ul>
          <div class="checks">
            <label class="check">
              <input type="checkbox" checked={zoom} onChange={(e) => setZoom(e.currentTarget.checked)} /> Clip the deviance near the
              threshold
            </label>
            <label class="check">
              <input type="checkbox" checked={focus} onChange={(e) => setFocus(e.currentTarget.checked)} /> Zoom μ_c on the
              confidence set
            </label>
          </div>
          <Exports
            links={[
              { href: `/api/calibrations/${job.id}/plot`, label: 'Profile SVG' },
              { href: `/api/calibrations/${job.id}`, label: 'Result JSON' },
            ]}
          />
        </section>
        <div class="stack">
          <section class="card" aria-labelledby="sum-h">
            <h2 id="sum-h">Result</h2>
            <Summary r={r} before={before} />
          </section>
          <section class="card" aria-labelledby="apply-h">
            <h2 id="apply-h">Apply</h2>
            <Apply id={job.id} />
          </section>
        </div>
      </div>
      <section class="card" aria-labelledby="ag-h">
        <h2 id="ag-h">Agreement before and after</h2>
        <BeforeAfterTable before={r.agreement.before} after={r.agreement.after} muBefore={before} muAfter={r.parameters.finger_friction} />
      </section>
      {(job.spec?.verification_ids ?? []).length > 0 && (
        <section class="card" aria-labelledby="fig-h">
          <h2 id="fig-h">Bench trials over R_g, before and after</h2>
          {job.spec!.verification_ids.map((vid, k) => (
            <BeforeAfterFigures key={vid} job={job} index={k} verificationId={vid} />
          ))}
          <p class="hint">
            Dots: bench successes; crosses: failures. Green where the model agrees, red where it does not, grey where it
            excludes the pose (interference at t = 0) or the pose lies off the lattice. Black: the boundary of R_g; dashed pink:
            R_a. After: a region job of the verification's region spec with the fingertips' friction set to the estimate.
          </p>
        </section>
      )}
    </>
  );
}

function VerificationLink({ id }: { id: string }) {
  const v = useGet<Verification>(`/api/verifications/${id}`);
  return <a href={`/verifications/${id}`}>{v.data?.name || shortId(id)}</a>;
}

/** What the job fits: the range, the level and the trials with where they come from. */
function Fitted({ job }: { job: CalibrationJob }) {
  const groups = job.spec?.groups ?? [];
  const g = groups[0];
  if (!g) return null;
  const fit = g.fit.finger_friction;
  const trials = groups.reduce((n, x) => n + (x.bench?.length ?? 0), 0);
  const ids = job.spec?.verification_ids ?? [];
  return (
    <p class="cal-fitted">
      Fits μ_c in [{fmt(fit.min)}, {fmt(fit.max)}] on {fit.steps ?? 41} steps at level {g.level ?? 0.95} to {trials} trials
      {ids.length > 0 && (
        <>
          {' '}
          of{' '}
          {ids.map((vid, k) => (
            <span key={vid}>
              {k > 0 && ', '}
              <VerificationLink id={vid} />
            </span>
          ))}
        </>
      )}
      .
    </p>
  );
}

export function CalibrationPage({ id }: { id: string }) {
  const job = usePolledJob<CalibrationJob>(`/api/calibrations/${id}`);
  const j = job.data;
  if (!j) return <Loading what="the calibration" error={job.error} />;
  return (
    <>
      <h1>Calibration {j.name || shortId(j.id)}</h1>
      <section class="card" aria-labelledby="prog-h">
        <h2 id="prog-h">Job</h2>
        <JobProgress kind="calibrations" job={j} perSecond={job.perSecond} onChanged={job.reload} unit="profile steps" />
        <Fitted job={j} />
      </section>
      {j.status === 'completed' && j.result && 'profile' in j.result && <ResultView job={j} />}
    </>
  );
}
