// Stored specifications: objects, hands, error regions R_a and strategy spaces, each with a form and a
// filterable, paged list.

import * as Plot from '@observablehq/plot';
import { useRef, useState } from 'preact/hooks';
import { del, post } from '../api';
import { PlotBox, fmt, shortId, when } from '../components/common';
import { dataPoint } from '../plots';
import { Field, Form, formatFriction, formatPoints, num, parseFriction, parsePoints } from '../components/form';
import { ListView } from '../components/ListView';
import type { ErrorRegionSpec, FingersSpec, HandSpec, ObjectSpec, Point, SpaceSpec, Stored } from '../types';

const MM = 1000;

function describeObject(s: ObjectSpec): string {
  switch (s.shape) {
    case 'disc':
      return `disc r = ${fmt(s.radius * MM)} mm`;
    case 'rectangle':
      return `rectangle ${fmt(s.width * MM)} × ${fmt(s.height * MM)} mm`;
    case 'polygon':
      return `polygon, ${s.vertices.length} vertices`;
    default:
      return JSON.stringify(s);
  }
}

function describeHand(s: HandSpec): string {
  const m = s.motion;
  const f = s.fingers;
  const r = [
    `r_F = ${fmt(f.radius * MM)} mm`,
    f.friction !== undefined ? `μ_c = ${formatFriction(f.friction)}` : '',
    f.tip ? `${f.tip} tips` : '',
  ]
    .filter(Boolean)
    .join(', ');
  if (m.kind === 'chuck') {
    const p = [
      m.l0 !== undefined ? `l0 = ${fmt(m.l0)} m` : 'l0 searched',
      m.l_dot !== undefined ? `l̇ = ${fmt(m.l_dot)} m/s` : 'l̇ searched',
      m.theta_dot !== undefined ? `θ̇ = ${fmt(m.theta_dot)} rad/s` : 'θ̇ searched',
    ];
    return `chuck, ${m.fingers} fingers, ${r}; ${p.join(', ')}`;
  }
  return `linear, ${m.fingers.length} fingers, ${r}${m.duration ? `, ${fmt(m.duration)} s` : ''}`;
}

function describeRa(s: ErrorRegionSpec): string {
  switch (s.shape) {
    case 'disc':
      return `disc r = ${fmt(s.radius * MM)} mm at (${fmt(s.center[0] * MM)}, ${fmt(s.center[1] * MM)}) mm`;
    case 'polygon':
      return `polygon, ${s.vertices.length} vertices`;
    case 'box':
      return `box x ${s.x.map((v) => fmt(v * MM)).join('…')} mm, y ${s.y.map((v) => fmt(v * MM)).join('…')} mm${
        s.theta ? `, θ ${s.theta.map((v) => fmt(v)).join('…')} rad` : ''
      }`;
    default:
      return JSON.stringify(s);
  }
}

function describeSpace(s: SpaceSpec): string {
  return Object.entries(s)
    .map(([k, r]) => `${k} ∈ [${fmt(r.min)}, ${fmt(r.max)}] step ${fmt(r.step)}`)
    .join('; ');
}

const specColumns = <S,>(describe: (s: S) => string) => [
  { label: 'Name', cell: (i: Stored<S>) => i.name || <em>unnamed</em> },
  { label: 'Specification', cell: (i: Stored<S>) => describe(i.spec) },
  { label: 'Id', cell: (i: Stored<S>) => <code title={i.id}>{shortId(i.id)}</code> },
  { label: 'Created', cell: (i: Stored<S>) => when(i.created_at) },
];

function DeleteButton({ path, reload, what }: { path: string; reload: () => void; what: string }) {
  return (
    <button
      type="button"
      class="secondary small"
      aria-label={`Delete ${what}`}
      onClick={async () => {
        if (!confirm(`Delete ${what}?`)) return;
        try {
          await del(path);
        } finally {
          reload();
        }
      }}
    >
      Delete
    </button>
  );
}

/** A polygon drawn by clicking on a plot in mm: each click adds a vertex. */
function PolygonDrawer({ points, onChange, label }: { points: Point[]; onChange: (p: Point[]) => void; label: string }) {
  const [extent, setExtent] = useState(50);
  // Clicks may come faster than the plot re-renders: add to the latest vertices, not a render's copy.
  const latest = useRef(points);
  latest.current = points;
  const render = (width: number) => {
    const w = Math.min(width, 420);
    const mm = points.map(([x, y]) => ({ x: x * MM, y: y * MM }));
    const closed = mm.length > 2 ? [...mm, mm[0]] : mm;
    return Plot.plot({
      width: w,
      aspectRatio: 1,
      marginLeft: 40,
      x: { domain: [-extent, extent], label: 'x [mm]', grid: true },
      y: { domain: [-extent, extent], label: 'y [mm]', grid: true },
      marks: [
        Plot.ruleX([0], { stroke: '#b0bec5' }),
        Plot.ruleY([0], { stroke: '#b0bec5' }),
        Plot.line(closed, { x: 'x', y: 'y', stroke: '#37474f', fill: '#ffcc80', fillOpacity: 0.5 }),
        Plot.dot(mm, { x: 'x', y: 'y', fill: '#e65100', r: 4 }),
        Plot.text(mm, { x: 'x', y: 'y', text: (_: unknown, i: number) => String(i + 1), dy: -10, fontSize: 11 }),
      ],
    });
  };
  const onPlot = (el: Element) => {
    const plot = el as Element & Plot.Plot;
    const svg = el.tagName.toLowerCase() === 'svg' ? el : el.querySelector(':scope > svg');
    if (!svg) return;
    (svg as SVGElement).style.cursor = 'crosshair';
    svg.addEventListener('click', (ev) => {
      const p = dataPoint(plot, ev as MouseEvent);
      if (!p || Math.abs(p.x) > extent || Math.abs(p.y) > extent) return;
      latest.current = [...latest.current, [Math.round(p.x) / MM, Math.round(p.y) / MM]];
      onChange(latest.current);
    });
  };
  return (
    <div class="drawer">
      <PlotBox label={label} render={render} deps={[points, extent]} onPlot={onPlot} class="draw-plot" />
      <div class="form-actions">
        <button type="button" class="secondary small" disabled={!points.length} onClick={() => onChange(points.slice(0, -1))}>
          Undo vertex
        </button>
        <button type="button" class="secondary small" disabled={!points.length} onClick={() => onChange([])}>
          Clear vertices
        </button>
        <label class="inline-label">
          extent ±
          <select value={extent} onChange={(e) => setExtent(Number(e.currentTarget.value))} aria-label="Drawing extent">
            {[20, 50, 100, 200].map((v) => (
              <option key={v} value={v}>
                {v} mm
              </option>
            ))}
          </select>
        </label>
      </div>
      <small class="hint">Click on the plot to add vertices (rounded to 1 mm), counter-clockwise.</small>
    </div>
  );
}

function ObjectForm({ onCreated }: { onCreated: () => void }) {
  const [name, setName] = useState('');
  const [shape, setShape] = useState<'disc' | 'rectangle' | 'polygon'>('disc');
  const [radius, setRadius] = useState('0.01');
  const [width, setWidth] = useState('0.06');
  const [height, setHeight] = useState('0.02');
  const [vertices, setVertices] = useState('-0.02, -0.01\n0.02, -0.01\n0.0, 0.02');
  const [drawError, setDrawError] = useState<string | null>(null);
  let drawn: Point[] = [];
  try {
    drawn = parsePoints(vertices);
  } catch {
    drawn = [];
  }
  const submit = async () => {
    let spec: ObjectSpec;
    if (shape === 'disc') spec = { shape, radius: num(radius) };
    else if (shape === 'rectangle') spec = { shape, width: num(width), height: num(height) };
    else spec = { shape, vertices: parsePoints(vertices) };
    await post('/api/objects', { name: name || undefined, spec });
    onCreated();
  };
  return (
    <Form label="New object" submitLabel="Store object" onSubmit={submit} success="Object stored.">
      <h3>New object</h3>
      <Field label="Name" pointer="/name">
        {(a) => <input {...a} value={name} onInput={(e) => setName(e.currentTarget.value)} />}
      </Field>
      <Field label="Shape" pointer="/spec/shape">
        {(a) => (
          <select {...a} value={shape} onChange={(e) => setShape(e.currentTarget.value as typeof shape)}>
            <option value="disc">disc</option>
            <option value="rectangle">rectangle</option>
            <option value="polygon">polygon</option>
          </select>
        )}
      </Field>
      {shape === 'disc' && (
        <Field label="Radius [m]" pointer="/spec/radius">
          {(a) => <input {...a} inputMode="decimal" value={radius} onInput={(e) => setRadius(e.currentTarget.value)} />}
        </Field>
      )}
      {shape === 'rectangle' && (
        <div class="row">
          <Field label="Width along X_O [m]" pointer="/spec/width">
            {(a) => <input {...a} inputMode="decimal" value={width} onInput={(e) => setWidth(e.currentTarget.value)} />}
          </Field>
          <Field label="Height [m]" pointer="/spec/height">
            {(a) => <input {...a} inputMode="decimal" value={height} onInput={(e) => setHeight(e.currentTarget.value)} />}
          </Field>
        </div>
      )}
      {shape === 'polygon' && (
        <>
          <Field
            label="Vertices [m], one “x, y” per line, counter-clockwise"
            pointer="/spec/vertices"
            deep
            hint={drawError ?? undefined}
          >
            {(a) => (
              <textarea
                {...a}
                rows={6}
                value={vertices}
                onInput={(e) => {
                  setVertices(e.currentTarget.value);
                  try {
                    parsePoints(e.currentTarget.value);
                    setDrawError(null);
                  } catch (err) {
                    setDrawError((err as Error).message);
                  }
                }}
              />
            )}
          </Field>
          <PolygonDrawer
            label="Polygon drawing area"
            points={drawn}
            onChange={(p) => {
              setVertices(formatPoints(p));
              setDrawError(null);
            }}
          />
        </>
      )}
    </Form>
  );
}

function HandForm({ onCreated }: { onCreated: () => void }) {
  const [name, setName] = useState('');
  const [radius, setRadius] = useState('0.005');
  const [kind, setKind] = useState<'chuck' | 'linear'>('chuck');
  const [fingers, setFingers] = useState('3');
  const [l0, setL0] = useState('0.03');
  const [lDot, setLDot] = useState('-0.001875');
  const [thetaDot, setThetaDot] = useState('0.785398163');
  const [lFinal, setLFinal] = useState('');
  const [linear, setLinear] = useState(
    '0.03, -0.0225, -0.004, 0.003\n0.0525, -0.0075, -0.007, 0.001\n-0.03, 0.0225, 0.004, -0.003\n-0.0525, 0.0075, 0.007, -0.001',
  );
  const [duration, setDuration] = useState('2.5');
  const [friction, setFriction] = useState('');
  const [tip, setTip] = useState('');
  const opt = (s: string) => (s.trim() === '' ? undefined : num(s));
  const submit = async () => {
    // Blank friction and label are left out of the document: frictionless, unlabelled tips as before.
    const fingerDoc: FingersSpec = { radius: num(radius) };
    const mu = parseFriction(friction);
    if (mu !== undefined) fingerDoc.friction = mu;
    if (tip.trim()) fingerDoc.tip = tip.trim();
    let spec: HandSpec;
    if (kind === 'chuck') {
      spec = {
        fingers: fingerDoc,
        motion: {
          kind,
          fingers: num(fingers),
          l0: opt(l0),
          l_dot: opt(lDot),
          theta_dot: opt(thetaDot),
          l_final: opt(lFinal),
        },
      };
    } else {
      const rows = linear
        .split('\n')
        .map((s) => s.trim())
        .filter(Boolean)
        .map((line, i) => {
          const v = line.split(/[,\s]+/).filter(Boolean).map(Number);
          if (v.length !== 4 || v.some((x) => !Number.isFinite(x))) throw new Error(`finger ${i + 1}: type “x, y, vx, vy”`);
          return { start: [v[0], v[1]] as Point, velocity: [v[2], v[3]] as Point };
        });
      spec = { fingers: fingerDoc, motion: { kind, fingers: rows, duration: opt(duration) } };
    }
    await post('/api/hands', { name: name || undefined, spec });
    onCreated();
  };
  return (
    <Form label="New hand" submitLabel="Store hand" onSubmit={submit} success="Hand stored.">
      <h3>New hand</h3>
      <Field label="Name" pointer="/name">
        {(a) => <input {...a} value={name} onInput={(e) => setName(e.currentTarget.value)} />}
      </Field>
      <div class="row">
        <Field label="Finger radius r_F [m]" pointer="/spec/fingers/radius">
          {(a) => <input {...a} inputMode="decimal" value={radius} onInput={(e) => setRadius(e.currentTarget.value)} />}
        </Field>
        <Field label="Motion" pointer="/spec/motion/kind">
          {(a) => (
            <select {...a} value={kind} onChange={(e) => setKind(e.currentTarget.value as typeof kind)}>
              <option value="chuck">chuck (closing spiral)</option>
              <option value="linear">linear (straight lines)</option>
            </select>
          )}
        </Field>
      </div>
      <div class="row">
        <Field
          label="Fingertip friction μ_c"
          pointer="/spec/fingers/friction"
          deep
          hint="blank: 0 (frictionless); one number, or one per finger separated by commas"
        >
          {(a) => (
            <input {...a} inputMode="decimal" placeholder="0" value={friction} onInput={(e) => setFriction(e.currentTarget.value)} />
          )}
        </Field>
        <Field label="Fingertip label" pointer="/spec/fingers/tip" hint="free text, e.g. bearing or normal (Fig. 14)">
          {(a) => (
            <>
              <input {...a} list="tip-labels" value={tip} onInput={(e) => setTip(e.currentTarget.value)} />
              <datalist id="tip-labels">
                <option value="bearing" />
                <option value="normal" />
              </datalist>
            </>
          )}
        </Field>
      </div>
      {kind === 'chuck' ? (
        <>
          <div class="row">
            <Field label="Fingers" pointer="/spec/motion/fingers">
              {(a) => <input {...a} inputMode="numeric" value={fingers} onInput={(e) => setFingers(e.currentTarget.value)} />}
            </Field>
            <Field label="l0 [m]" pointer="/spec/motion/l0" hint="blank: searched">
              {(a) => <input {...a} inputMode="decimal" value={l0} onInput={(e) => setL0(e.currentTarget.value)} />}
            </Field>
          </div>
          <div class="row">
            <Field label="l_dot [m/s]" pointer="/spec/motion/l_dot" hint="blank: searched">
              {(a) => <input {...a} inputMode="decimal" value={lDot} onInput={(e) => setLDot(e.currentTarget.value)} />}
            </Field>
            <Field label="theta_dot [rad/s]" pointer="/spec/motion/theta_dot" hint="blank: searched">
              {(a) => (
                <input {...a} inputMode="decimal" value={thetaDot} onInput={(e) => setThetaDot(e.currentTarget.value)} />
              )}
            </Field>
          </div>
          <Field label="l_final [m]" pointer="/spec/motion/l_final" hint="blank: r_O + r_F for a disc">
            {(a) => <input {...a} inputMode="decimal" value={lFinal} onInput={(e) => setLFinal(e.currentTarget.value)} />}
          </Field>
        </>
      ) : (
        <>
          <Field label="Fingers [m, m/s]: one “x, y, vx, vy” per line" pointer="/spec/motion/fingers" deep>
            {(a) => <textarea {...a} rows={5} value={linear} onInput={(e) => setLinear(e.currentTarget.value)} />}
          </Field>
          <Field label="Duration [s]" pointer="/spec/motion/duration">
            {(a) => <input {...a} inputMode="decimal" value={duration} onInput={(e) => setDuration(e.currentTarget.value)} />}
          </Field>
        </>
      )}
      <p class="hint">Leave chuck parameters blank to search over them in a strategy space.</p>
    </Form>
  );
}

function RaForm({ onCreated }: { onCreated: () => void }) {
  const [name, setName] = useState('');
  const [shape, setShape] = useState<'disc' | 'polygon' | 'box'>('disc');
  const [cx, setCx] = useState('0');
  const [cy, setCy] = useState('0');
  const [radius, setRadius] = useState('0.01');
  const [vertices, setVertices] = useState('-0.005, -0.005\n0.005, -0.005\n0.005, 0.005\n-0.005, 0.005');
  const [x, setX] = useState('-0.005, 0.005');
  const [y, setY] = useState('-0.005, 0.005');
  const [theta, setTheta] = useState('');
  const pair = (s: string) => s.split(/[,\s]+/).filter(Boolean).map(Number) as Point;
  const submit = async () => {
    let spec: ErrorRegionSpec;
    if (shape === 'disc') spec = { shape, center: [num(cx), num(cy)], radius: num(radius) };
    else if (shape === 'polygon') spec = { shape, vertices: parsePoints(vertices) };
    else spec = { shape, x: pair(x), y: pair(y), ...(theta.trim() ? { theta: pair(theta) } : {}) };
    await post('/api/error-regions', { name: name || undefined, spec });
    onCreated();
  };
  return (
    <Form label="New error region" submitLabel="Store R_a" onSubmit={submit} success="Error region stored.">
      <h3>New error region R_a</h3>
      <Field label="Name" pointer="/name">
        {(a) => <input {...a} value={name} onInput={(e) => setName(e.currentTarget.value)} />}
      </Field>
      <Field label="Shape" pointer="/spec/shape">
        {(a) => (
          <select {...a} value={shape} onChange={(e) => setShape(e.currentTarget.value as typeof shape)}>
            <option value="disc">disc</option>
            <option value="polygon">polygon</option>
            <option value="box">box (x, y, optional θ)</option>
          </select>
        )}
      </Field>
      {shape === 'disc' && (
        <div class="row three">
          <Field label="Centre x [m]" pointer={['/spec/center', '/spec/center/0']}>
            {(a) => <input {...a} inputMode="decimal" value={cx} onInput={(e) => setCx(e.currentTarget.value)} />}
          </Field>
          <Field label="Centre y [m]" pointer="/spec/center/1">
            {(a) => <input {...a} inputMode="decimal" value={cy} onInput={(e) => setCy(e.currentTarget.value)} />}
          </Field>
          <Field label="Radius [m]" pointer="/spec/radius">
            {(a) => <input {...a} inputMode="decimal" value={radius} onInput={(e) => setRadius(e.currentTarget.value)} />}
          </Field>
        </div>
      )}
      {shape === 'polygon' && (
        <Field label="Vertices [m], one “x, y” per line" pointer="/spec/vertices" deep>
          {(a) => <textarea {...a} rows={5} value={vertices} onInput={(e) => setVertices(e.currentTarget.value)} />}
        </Field>
      )}
      {shape === 'box' && (
        <div class="row three">
          <Field label="x range “min, max” [m]" pointer="/spec/x" deep>
            {(a) => <input {...a} value={x} onInput={(e) => setX(e.currentTarget.value)} />}
          </Field>
          <Field label="y range [m]" pointer="/spec/y" deep>
            {(a) => <input {...a} value={y} onInput={(e) => setY(e.currentTarget.value)} />}
          </Field>
          <Field label="θ range [rad] (optional)" pointer="/spec/theta" deep>
            {(a) => <input {...a} value={theta} onInput={(e) => setTheta(e.currentTarget.value)} />}
          </Field>
        </div>
      )}
    </Form>
  );
}

const PARAMS = ['l0', 'l_dot', 'theta_dot', 'l_final', 'speed_scale', 'approach'];

interface SpaceRow {
  param: string;
  min: string;
  max: string;
  step: string;
}

function SpaceForm({ onCreated }: { onCreated: () => void }) {
  const [name, setName] = useState('');
  const [rows, setRows] = useState<SpaceRow[]>([
    { param: 'l_dot', min: '-0.003', max: '-0.001', step: '0.0002' },
    { param: 'theta_dot', min: '0', max: '1.5707963268', step: '0.2617993878' },
    { param: 'l0', min: '0.02', max: '0.04', step: '0.002' },
  ]);
  const update = (i: number, patch: Partial<SpaceRow>) => setRows(rows.map((r, k) => (k === i ? { ...r, ...patch } : r)));
  const submit = async () => {
    const spec: SpaceSpec = {};
    for (const r of rows) spec[r.param] = { min: num(r.min), max: num(r.max), step: num(r.step) };
    await post('/api/spaces', { name: name || undefined, spec });
    onCreated();
  };
  return (
    <Form label="New strategy space" submitLabel="Store space" onSubmit={submit} success="Strategy space stored.">
      <h3>New strategy space</h3>
      <Field label="Name" pointer="/name">
        {(a) => <input {...a} value={name} onInput={(e) => setName(e.currentTarget.value)} />}
      </Field>
      {rows.map((r, i) => (
        <fieldset key={i} class="row space-row">
          <legend class="visually-hidden">Parameter {i + 1}</legend>
          <Field label="Parameter" pointer={`/spec/${r.param}`} deep>
            {(a) => (
              <select {...a} value={r.param} onChange={(e) => update(i, { param: e.currentTarget.value })}>
                {PARAMS.map((p) => (
                  <option key={p} value={p}>
                    {p}
                  </option>
                ))}
              </select>
            )}
          </Field>
          <Field label="min">
            {(a) => <input {...a} inputMode="decimal" value={r.min} onInput={(e) => update(i, { min: e.currentTarget.value })} />}
          </Field>
          <Field label="max">
            {(a) => <input {...a} inputMode="decimal" value={r.max} onInput={(e) => update(i, { max: e.currentTarget.value })} />}
          </Field>
          <Field label="step">
            {(a) => (
              <input {...a} inputMode="decimal" value={r.step} onInput={(e) => update(i, { step: e.currentTarget.value })} />
            )}
          </Field>
          <button
            type="button"
            class="secondary small remove"
            aria-label={`Remove parameter ${r.param}`}
            onClick={() => setRows(rows.filter((_, k) => k !== i))}
          >
            ×
          </button>
        </fieldset>
      ))}
      <button
        type="button"
        class="secondary small"
        onClick={() => setRows([...rows, { param: PARAMS.find((p) => !rows.some((r) => r.param === p)) ?? 'l0', min: '', max: '', step: '' }])}
      >
        Add parameter
      </button>
      <p class="hint">Units: l0, l_final in m; l_dot in m/s; theta_dot in rad/s; speed_scale and approach as the hand defines them.</p>
    </Form>
  );
}

const TABS = [
  { key: 'objects', label: 'Objects' },
  { key: 'hands', label: 'Hands' },
  { key: 'error-regions', label: 'Error regions R_a' },
  { key: 'spaces', label: 'Strategy spaces' },
] as const;

type Tab = (typeof TABS)[number]['key'];

export function SpecsPage() {
  const initial = (new URLSearchParams(location.search).get('tab') as Tab) || 'objects';
  const [tab, setTab] = useState<Tab>(TABS.some((t) => t.key === initial) ? initial : 'objects');
  const [refresh, setRefresh] = useState(0);
  const bump = () => setRefresh((r) => r + 1);
  const select = (t: Tab) => {
    setTab(t);
    history.replaceState(null, '', `/specs?tab=${t}`);
  };
  const onKey = (e: KeyboardEvent) => {
    const i = TABS.findIndex((t) => t.key === tab);
    let j = i;
    if (e.key === 'ArrowRight') j = (i + 1) % TABS.length;
    else if (e.key === 'ArrowLeft') j = (i + TABS.length - 1) % TABS.length;
    else return;
    e.preventDefault();
    select(TABS[j].key);
    document.getElementById(`tab-${TABS[j].key}`)?.focus();
  };
  const nameFilter = [{ param: 'name', label: 'Name contains' }];
  return (
    <>
      <h1>Specifications</h1>
      <div role="tablist" aria-label="Kinds of specification" class="tabs" onKeyDown={onKey}>
        {TABS.map((t) => (
          <button
            key={t.key}
            id={`tab-${t.key}`}
            role="tab"
            type="button"
            aria-selected={tab === t.key}
            aria-controls={`panel-${t.key}`}
            tabIndex={tab === t.key ? 0 : -1}
            onClick={() => select(t.key)}
          >
            {t.label}
          </button>
        ))}
      </div>
      <div role="tabpanel" id={`panel-${tab}`} aria-labelledby={`tab-${tab}`} class="two-col">
        {tab === 'objects' && (
          <>
            <section class="card">
              <ObjectForm onCreated={bump} />
            </section>
            <ListView<Stored<ObjectSpec>>
              title="Objects"
              path="/api/objects"
              refresh={refresh}
              filters={nameFilter}
              columns={specColumns(describeObject)}
              actions={(i, reload) => <DeleteButton path={`/api/objects/${i.id}`} reload={reload} what={`object ${i.name || shortId(i.id)}`} />}
            />
          </>
        )}
        {tab === 'hands' && (
          <>
            <section class="card">
              <HandForm onCreated={bump} />
            </section>
            <ListView<Stored<HandSpec>>
              title="Hands"
              path="/api/hands"
              refresh={refresh}
              filters={nameFilter}
              columns={specColumns(describeHand)}
              actions={(i, reload) => <DeleteButton path={`/api/hands/${i.id}`} reload={reload} what={`hand ${i.name || shortId(i.id)}`} />}
            />
          </>
        )}
        {tab === 'error-regions' && (
          <>
            <section class="card">
              <RaForm onCreated={bump} />
            </section>
            <ListView<Stored<ErrorRegionSpec>>
              title="Error regions"
              path="/api/error-regions"
              refresh={refresh}
              filters={nameFilter}
              columns={specColumns(describeRa)}
              actions={(i, reload) => (
                <DeleteButton path={`/api/error-regions/${i.id}`} reload={reload} what={`error region ${i.name || shortId(i.id)}`} />
              )}
            />
          </>
        )}
        {tab === 'spaces' && (
          <>
            <section class="card">
              <SpaceForm onCreated={bump} />
            </section>
            <ListView<Stored<SpaceSpec>>
              title="Strategy spaces"
              path="/api/spaces"
              refresh={refresh}
              filters={nameFilter}
              columns={specColumns(describeSpace)}
              actions={(i, reload) => <DeleteButton path={`/api/spaces/${i.id}`} reload={reload} what={`space ${i.name || shortId(i.id)}`} />}
            />
          </>
        )}
      </div>
    </>
  );
}
