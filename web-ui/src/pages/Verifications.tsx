// Bench verifications (Fig. 14): CSV upload by file picker or drag and drop for a completed region job,
// the list, and the view of one: successes and failures over the simulated boundary and the agreement.
// JSON uploads may name fingertip models (label → mu_c): outcomes of that label are simulated with them,
// and the view compares each fingertip with its own model (by_fingertip).

import { useLocation } from 'preact-iso';
import { useMemo, useState } from 'preact/hooks';
import { ApiError, messageOf, post } from '../api';
import { previewBench } from '../benchPreview';
import { Exports, Loading, PlotBox, fmt, pct, shortId, when } from '../components/common';
import { num, parseFriction } from '../components/form';
import { ListView } from '../components/ListView';
import { SpecSelect } from '../components/SpecSelect';
import { useGet } from '../hooks';
import { benchPlot } from '../plots';
import type { AgreementCounts, FingertipModel, Geometry, Page, RegionJob, Verification } from '../types';
import { show, toShown, unitOf, useUnits } from '../units';
import { latticeText } from './Regions';

/** A region job in a picker: its name (or when it was made) and its lattice and result, not its id. */
export function describeRegionJob(item: { id: string; name: string; [k: string]: unknown }): string {
  const j = item as unknown as RegionJob;
  const name = j.name || `unnamed region job of ${when(j.created_at)}`;
  const r = j.result;
  return r ? `${name} — ${latticeText(r)}, ${r.permissible} of ${r.total} permissible` : `${name} (${j.status})`;
}

interface ModelRow {
  label: string;
  friction: string;
}

const isJson = (f: File) => /\.json$/i.test(f.name) || f.type === 'application/json';

/** The models typed in the form, as the upload's `fingertips` (rows with a blank label are skipped). */
function modelsOf(rows: ModelRow[]): Record<string, FingertipModel> {
  const out: Record<string, FingertipModel> = {};
  for (const r of rows) {
    const label = r.label.trim();
    if (!label) continue;
    out[label] = { friction: parseFriction(r.friction) ?? num(r.friction) };
  }
  return out;
}

/** A JSON upload's body: the file holds the outcomes (a list, or an object with `outcomes`). */
function jsonBody(text: string, regionId: string, name: string, models: Record<string, FingertipModel>): Record<string, unknown> {
  let doc: unknown;
  try {
    doc = JSON.parse(text);
  } catch (e) {
    throw new Error(`the file is not JSON: ${(e as Error).message}`);
  }
  const obj = Array.isArray(doc) ? { outcomes: doc } : (doc as Record<string, unknown>);
  if (!obj || typeof obj !== 'object' || !Array.isArray(obj.outcomes)) {
    throw new Error('a JSON file holds a list of outcomes, or {"outcomes": [...]}');
  }
  const fingertips = { ...((obj.fingertips as Record<string, FingertipModel>) ?? {}), ...models };
  return {
    ...obj,
    region_id: regionId,
    name: name || (obj.name as string | undefined),
    ...(Object.keys(fingertips).length ? { fingertips } : {}),
  };
}

interface Pending {
  file: File;
  text: string;
  json: boolean;
}

/** What the file holds and what the service will answer, before anything is sent. */
function PreviewPanel({
  pending,
  region,
  busy,
  onSubmit,
  onCancel,
}: {
  pending: Pending;
  region: RegionJob | null;
  busy: boolean;
  onSubmit: () => void;
  onCancel: () => void;
}) {
  const p = useMemo(() => previewBench(pending.text, pending.json, region?.result ?? null), [pending, region]);
  const tips = Object.entries(p.fingertips);
  return (
    <section class="bench-preview" aria-label="Preview of the bench file" aria-live="polite">
      <h3>
        Preview of <code>{pending.file.name}</code> ({pending.json ? 'JSON' : 'CSV'}, not sent yet)
      </h3>
      <dl class="facts preview-facts">
        <div>
          <dt>Rows (outcomes)</dt>
          <dd class="preview-rows">{p.rows}</dd>
        </div>
        <div>
          <dt>Successes · failures</dt>
          <dd class="preview-split">
            {p.successes} · {p.failures}
          </dd>
        </div>
        <div>
          <dt>On the region's lattice</dt>
          <dd class="preview-on">{region?.result ? p.onLattice : '—'}</dd>
        </div>
        <div>
          <dt>Off the lattice (simulated on their own)</dt>
          <dd class="preview-off">{region?.result ? p.offLattice : '—'}</dd>
        </div>
        <div>
          <dt>Duplicate poses</dt>
          <dd class={`preview-duplicates ${p.duplicates.length ? 'bad' : ''}`}>{p.duplicates.length}</dd>
        </div>
        <div>
          <dt>Outside the region's window</dt>
          <dd class={`preview-outside ${p.outside ? 'bad' : ''}`}>{region?.result ? p.outside : '—'}</dd>
        </div>
        {tips.length > 0 && (
          <div class="wide">
            <dt>Fingertips</dt>
            <dd class="preview-tips">{tips.map(([t, n]) => `${t} (${n})`).join(', ')}</dd>
          </div>
        )}
      </dl>
      {p.duplicates.length > 0 && (
        <p class="hint preview-duplicate-list">
          Repeated: {p.duplicates.slice(0, 5).map(([k, j]) => `row ${k + 1} repeats row ${j + 1}`).join('; ')}
          {p.duplicates.length > 5 ? `; and ${p.duplicates.length - 5} more` : ''} (rows counted from 1 after the header).
        </p>
      )}
      {!region?.result ? (
        <p class="preview-verdict">Choose a completed region job to check the poses against its lattice.</p>
      ) : p.errors.length ? (
        <div class="form-error preview-verdict refused" role="alert">
          <strong>The service will refuse this upload (422):</strong>
          <ul>
            {p.errors.slice(0, 8).map((e) => (
              <li key={e.pointer + e.message}>
                <code>{e.pointer || '/'}</code>: {e.message}
              </li>
            ))}
            {p.errors.length > 8 && <li>and {p.errors.length - 8} more</li>}
          </ul>
        </div>
      ) : (
        <p class="preview-verdict accepted">
          The service will accept it: {p.onLattice} poses judged by the region's cells
          {p.offLattice ? `, ${p.offLattice} simulated on their own` : ''}.
        </p>
      )}
      <div class="form-actions">
        <button type="button" onClick={onSubmit} disabled={busy}>
          {busy ? 'Uploading…' : 'Submit upload'}
        </button>
        <button type="button" class="secondary" onClick={onCancel} disabled={busy}>
          Cancel
        </button>
      </div>
    </section>
  );
}

function Upload({ initialRegion, onUploaded }: { initialRegion: string; onUploaded: (v: Verification) => void }) {
  const [regionId, setRegionId] = useState(initialRegion);
  const [name, setName] = useState('');
  const [pending, setPending] = useState<Pending | null>(null);
  const [over, setOver] = useState(false);
  const [busy, setBusy] = useState(false);
  const [error, setError] = useState<ApiError | string | null>(null);
  const [models, setModels] = useState<ModelRow[]>([]);
  const region = useGet<RegionJob>(regionId ? `/api/regions/${regionId}` : null);
  const updateModel = (i: number, patch: Partial<ModelRow>) => setModels(models.map((m, k) => (k === i ? { ...m, ...patch } : m)));
  /** A file picked or dropped: read and previewed, not sent. */
  const pick = async (f: File) => {
    setError(null);
    try {
      setPending({ file: f, text: await f.text(), json: isJson(f) });
    } catch (e) {
      setError(`the file could not be read: ${messageOf(e)}`);
    }
  };
  const send = async () => {
    if (!pending) return;
    const f = pending.file;
    if (!regionId) {
      setError('Choose the region job the bench outcomes check first.');
      return;
    }
    const given = modelsOf(models);
    if (!pending.json && Object.keys(given).length) {
      setError('Fingertip models go with a JSON upload: give the outcomes as a .json file, or remove the models.');
      return;
    }
    setBusy(true);
    try {
      const text = pending.text;
      const v = pending.json
        ? await post<Verification>('/api/verifications', jsonBody(text, regionId, name || f.name, given))
        : await post<Verification>('/api/verifications', undefined, {
            query: { region_id: regionId, name: name || f.name },
            raw: { data: text, contentType: 'text/csv' },
          });
      setError(null);
      onUploaded(v);
    } catch (e) {
      setError(e instanceof ApiError ? e : messageOf(e));
    } finally {
      setBusy(false);
    }
  };
  return (
    <section class="card" aria-labelledby="up-h">
      <h2 id="up-h">Upload bench outcomes</h2>
      <div class="field">
        <label for="up-region">Region job</label>
        <SpecSelect
          path="/api/regions"
          query={{ status: 'completed' }}
          value={regionId}
          onChange={setRegionId}
          aria={{ id: 'up-region' }}
          describe={describeRegionJob}
        />
      </div>
      <div class="field">
        <label for="up-name">Name</label>
        <input id="up-name" value={name} onInput={(e) => setName(e.currentTarget.value)} placeholder="the file's name" />
      </div>
      <fieldset class="fingertip-models">
        <legend>Fingertip models (JSON uploads)</legend>
        {models.map((m, i) => (
          <div class="row model-row" key={i}>
            <div class="field">
              <label for={`tip-label-${i}`}>Fingertip label</label>
              <input
                id={`tip-label-${i}`}
                list="up-tip-labels"
                value={m.label}
                onInput={(e) => updateModel(i, { label: e.currentTarget.value })}
              />
            </div>
            <div class="field">
              <label for={`tip-mu-${i}`}>Friction μ_c</label>
              <input
                id={`tip-mu-${i}`}
                inputMode="decimal"
                value={m.friction}
                placeholder="0.3, or one per finger"
                onInput={(e) => updateModel(i, { friction: e.currentTarget.value })}
              />
            </div>
            <button
              type="button"
              class="secondary small remove"
              aria-label={`Remove fingertip model ${m.label || i + 1}`}
              onClick={() => setModels(models.filter((_, k) => k !== i))}
            >
              ×
            </button>
          </div>
        ))}
        <datalist id="up-tip-labels">
          <option value="bearing" />
          <option value="normal" />
        </datalist>
        <button type="button" class="secondary small" onClick={() => setModels([...models, { label: models.length ? '' : 'normal', friction: '' }])}>
          Add fingertip model
        </button>
        <small class="hint">
          Outcomes whose <code>fingertip</code> names a model are simulated with its friction (one μ_c, or one per finger); the
          others with the region's own fingers.
          {models.some((m) => m.label.trim()) && (
            <>
              {' '}
              Sent as <code class="models-json">fingertips: {JSON.stringify(modelsOf(models))}</code>
            </>
          )}
        </small>
      </fieldset>
      <div class="field">
        <label for="up-file">Bench file (CSV or JSON)</label>
        <input
          id="up-file"
          type="file"
          accept=".csv,text/csv,.json,application/json"
          aria-describedby="up-hint"
          onChange={(e) => {
            const f = e.currentTarget.files?.[0];
            if (f) pick(f);
            // Picking the same file again after Cancel reads it again.
            e.currentTarget.value = '';
          }}
        />
      </div>
      <div
        class={`dropzone ${over ? 'over' : ''}`}
        role="region"
        aria-label="Drop a CSV or JSON file here"
        tabIndex={0}
        onDragEnter={(e) => {
          e.preventDefault();
          setOver(true);
        }}
        onDragOver={(e) => {
          e.preventDefault();
          if (e.dataTransfer) e.dataTransfer.dropEffect = 'copy';
        }}
        onDragLeave={() => setOver(false)}
        onDrop={(e) => {
          e.preventDefault();
          setOver(false);
          const f = e.dataTransfer?.files?.[0];
          if (f) pick(f);
        }}
        onKeyDown={(e) => {
          if (e.key === 'Enter' || e.key === ' ') {
            e.preventDefault();
            document.getElementById('up-file')?.click();
          }
        }}
      >
        {pending ? `${pending.file.name} is previewed below. Drop another CSV or JSON file here.` : 'Drop a CSV or JSON file here'}
      </div>
      {pending && (
        <PreviewPanel
          pending={pending}
          region={region.data}
          busy={busy}
          onSubmit={send}
          onCancel={() => {
            setPending(null);
            setError(null);
          }}
        />
      )}
      <small id="up-hint" class="hint">
        CSV: columns <code>x,y[,theta],success[,fingertip][,notes]</code> in metres and radians; success as true/false, 1/0 or
        yes/no. JSON: <code>[{'{'}"x", "y", "theta"?, "success", "fingertip"?, "notes"?{'}'}, …]</code> or{' '}
        <code>{'{'}"outcomes": [...]{'}'}</code>, same units (files are always in SI, whatever the unit choice). The file is
        previewed before it is sent; poses off the region's lattice are simulated on their own.
      </small>
      {error && (
        <div class="form-error" role="alert">
          {typeof error === 'string' ? (
            <p>{error}</p>
          ) : (
            <>
              <strong>
                {error.title} ({error.status})
              </strong>
              <p>{messageOf(error)}</p>
              {error.errors.length > 0 && (
                <ul>
                  {error.errors.map((e) => (
                    <li key={e.pointer + e.message}>
                      <code>{e.pointer || '/'}</code>: {e.message}
                    </li>
                  ))}
                </ul>
              )}
            </>
          )}
        </div>
      )}
    </section>
  );
}

export function VerificationsPage() {
  const { route, query } = useLocation();
  const [regionFilter] = useState(query.region_id ?? '');
  // The region jobs by id: the filter's choice and the list's names.
  const regions = useGet<Page<RegionJob>>('/api/regions', { status: 'completed', limit: 200 });
  const byId = new Map((regions.data?.items ?? []).map((j) => [j.id, j]));
  const regionName = (id: string) => byId.get(id)?.name || shortId(id);
  return (
    <>
      <h1>Bench verification</h1>
      <div class="two-col">
        <Upload initialRegion={regionFilter} onUploaded={(v) => route(`/verifications/${v.id}`)} />
        <ListView<Verification>
          title="Verifications"
          path="/api/verifications"
          initial={regionFilter ? { region_id: regionFilter } : undefined}
          filters={[
            {
              param: 'region_id',
              label: 'Region',
              options: (regions.data?.items ?? []).map((j) => ({ value: j.id, label: describeRegionJob(j as unknown as { id: string; name: string }) })),
            },
          ]}
          columns={[
            { label: 'Verification', cell: (v) => <a href={`/verifications/${v.id}`}>{v.name || shortId(v.id)}</a> },
            { label: 'Region', cell: (v) => <a href={`/regions/${v.region_id}`}>{regionName(v.region_id)}</a> },
            { label: 'Points', cell: (v) => v.agreement.points },
            { label: 'Accuracy', cell: (v) => pct(v.agreement.accuracy) },
            { label: 'IoU', cell: (v) => pct(v.agreement.iou) },
            { label: 'Uploaded', cell: (v) => when(v.created_at) },
          ]}
        />
      </div>
    </>
  );
}

/** The confusion matrix and rates (simulation as the prediction, the bench as the observation). */
export function AgreementTable({ a, caption }: { a: AgreementCounts; caption: string }) {
  return (
    <div class="agreement">
      <table class="confusion">
        <caption>{caption}</caption>
        <thead>
          <tr>
            <td />
            <th scope="col">observed success</th>
            <th scope="col">observed failure</th>
          </tr>
        </thead>
        <tbody>
          <tr>
            <th scope="row">predicted permissible</th>
            <td class="tp">{a.true_positive}</td>
            <td class="fp">{a.false_positive}</td>
          </tr>
          <tr>
            <th scope="row">predicted not permissible</th>
            <td class="fn">{a.false_negative}</td>
            <td class="tn">{a.true_negative}</td>
          </tr>
        </tbody>
      </table>
      <dl class="facts rates">
        <div>
          <dt>Accuracy</dt>
          <dd class="accuracy">{pct(a.accuracy)}</dd>
        </div>
        <div>
          <dt>IoU</dt>
          <dd class="iou">{pct(a.iou)}</dd>
        </div>
        <div>
          <dt>Precision</dt>
          <dd>{pct(a.precision)}</dd>
        </div>
        <div>
          <dt>Recall</dt>
          <dd>{pct(a.recall)}</dd>
        </div>
        <div>
          <dt>Compared</dt>
          <dd class="compared">{a.compared}</dd>
        </div>
        <div>
          <dt>Excluded</dt>
          <dd>{a.excluded}</dd>
        </div>
      </dl>
    </div>
  );
}

/** Agreement per fingertip label, each with the model that simulated it (Fig. 14 (a) and (b)). */
export function FingertipTable({ v }: { v: Verification }) {
  const tips = Object.entries(v.agreement.by_fingertip);
  if (!tips.length) return null;
  const outcomes = v.outcomes ?? [];
  const modelOf = (tip: string) => {
    const own = outcomes.filter((o) => o.fingertip === tip);
    if (!own.length) return '—';
    return own.every((o) => o.model === tip) ? 'its own' : own.some((o) => o.model === tip) ? 'mixed' : "region's";
  };
  return (
    <div class="table-scroll">
      <table class="by-fingertip">
        <caption>Agreement by fingertip</caption>
        <thead>
          <tr>
            <th scope="col">fingertip</th>
            <th scope="col" title="the fingertip model that simulated these poses: the label's own (from the upload) or the region's">
              model
            </th>
            <th scope="col" title="poses compared">n</th>
            <th scope="col" title="predicted permissible, observed success">TP</th>
            <th scope="col" title="predicted permissible, observed failure">FP</th>
            <th scope="col" title="predicted not permissible, observed failure">TN</th>
            <th scope="col" title="predicted not permissible, observed success">FN</th>
            <th scope="col">accuracy</th>
            <th scope="col">IoU</th>
          </tr>
        </thead>
        <tbody>
          {tips.map(([tip, c]) => (
            <tr key={tip} data-fingertip={tip}>
              <th scope="row">{tip}</th>
              <td class="model">{modelOf(tip)}</td>
              <td>{c.compared}</td>
              <td class="tp">{c.true_positive}</td>
              <td class="fp">{c.false_positive}</td>
              <td class="tn">{c.true_negative}</td>
              <td class="fn">{c.false_negative}</td>
              <td class="tip-accuracy">{pct(c.accuracy)}</td>
              <td>{pct(c.iou)}</td>
            </tr>
          ))}
        </tbody>
      </table>
    </div>
  );
}

/** Fig. 14 for one verification: its outcomes over the boundary of its region job, a panel per fingertip. */
export function BenchFigure({ v, title }: { v: Verification; title?: string }) {
  const region = useGet<RegionJob>(`/api/regions/${v.region_id}`);
  const geometry = useGet<Geometry>(`/api/regions/${v.region_id}/geometry`);
  const outcomes = v.outcomes ?? [];
  const tips = [...new Set(outcomes.map((o) => o.fingertip))];
  const result = region.data?.result ?? null;
  const boundary = result?.boundary ?? result?.boundaries?.[0] ?? [];
  return (
    <div class={`bench-panels ${tips.length > 1 ? 'multi' : ''}`}>
      {tips.map((tip) => (
        <PlotBox
          key={tip}
          label={`Bench outcomes${tip ? ` with the ${tip} fingertip` : ''} over the simulated boundary`}
          class="bench-plot"
          deps={[v, boundary, geometry.data, tip, result]}
          render={(w) =>
            benchPlot({
              outcomes: outcomes.filter((o) => o.fingertip === tip),
              // Every panel over the same window: the region's lattice and every pose of the upload.
              all: outcomes,
              grid: result?.grid ?? null,
              boundary,
              ra: geometry.data?.ra,
              width: Math.min(w, 720),
              title: tip ? `${title ? `${title}, ` : ''}fingertip: ${tip}` : title,
            })
          }
        />
      ))}
    </div>
  );
}

export function VerificationPage({ id }: { id: string }) {
  const { data: v, error } = useGet<Verification>(`/api/verifications/${id}`);
  const region = useGet<RegionJob>(v ? `/api/regions/${v.region_id}` : null);
  const units = useUnits();
  if (!v) return <Loading what="the verification" error={error} />;
  const a = v.agreement;
  const pose = (p: number[]) =>
    `(${fmt(toShown('length', p[0], units))}, ${fmt(toShown('length', p[1], units))}) ${unitOf('length', units)}${
      p.length > 2 ? `, θ = ${show('angle', p[2], units)}` : ''
    }`;
  return (
    <>
      <h1>Verification {v.name || shortId(v.id)}</h1>
      <section class="card bench-figure-card" aria-labelledby="bf-h">
        <h2 id="bf-h">Bench outcomes over the simulated boundary (Fig. 14)</h2>
        <BenchFigure v={v} />
        <p class="hint">
          Dots: bench successes; crosses: failures. Green where the simulation agrees, red where it does not, grey where the
          simulation excludes the pose (interference at t = 0). The black line is the simulated boundary of R_g, the dashed pink
          line R_a (as in the exported figures).
        </p>
      </section>
      <div class="two-col">
        <section class="card" aria-labelledby="ag-h">
          <h2 id="ag-h">Agreement</h2>
          <p>
            {a.points} poses uploaded ({a.simulated_off_lattice} off the region's lattice, simulated on their own), for region{' '}
            <a href={`/regions/${v.region_id}`}>{region.data?.name || shortId(v.region_id)}</a>.
          </p>
          <AgreementTable a={a} caption="All fingertips" />
        </section>
        <div class="stack">
          <section class="card" aria-labelledby="tips-h">
            <h2 id="tips-h">By fingertip, disagreements and exports</h2>
            <FingertipTable v={v} />
            {a.disagreements.length > 0 && (
              <details>
                <summary>{a.disagreements.length} poses where they disagree</summary>
                <ul class="points">
                  {a.disagreements.map((p, i) => (
                    <li key={i}>{pose(p)}</li>
                  ))}
                </ul>
              </details>
            )}
            <Exports
              links={[
                { href: `/api/verifications/${v.id}/outcomes.csv`, label: 'Outcomes CSV' },
                { href: `/api/verifications/${v.id}/plot`, label: 'Fig. 14 SVG' },
              ]}
            />
            <p>
              <a href={`/compare?a=${v.region_id}&b=${v.id}`}>Compare with its region →</a>
            </p>
            <p>
              <a href={`/calibrations?verification_id=${v.id}`} class="calibrate-link">
                Calibrate μ_c from these trials →
              </a>
            </p>
          </section>
        </div>
      </div>
    </>
  );
}
