// Stored specifications: objects, hands, error regions R_a and strategy spaces, each with a form and a
// filterable, paged list.

import * as Plot from '@observablehq/plot';
import type { ComponentType } from 'preact';
import { useRef, useState } from 'preact/hooks';
import { del, messageOf, request } from '../api';
import { PlotBox, fmt, shortId, when } from '../components/common';
import { dataPoint } from '../plots';
import { Field, NamedForm, type NamedFormProps, SelectField, TextField, formatFriction, formatPoints, num, parseFriction, parsePoints } from '../components/form';
import { ListView } from '../components/ListView';
import type { ErrorRegionSpec, FingersSpec, HandSpec, ObjectSpec, PartPreview, Point, SpaceSpec, Stored } from '../types';
import {
  type Quantity,
  factor,
  label as ul,
  paramQuantity,
  show,
  siOf,
  toSI,
  toShown,
  unitOf,
  useQuantity,
  useUnitText,
  useUnits,
  type Units,
  convertText,
  getUnits,
  inputText,
} from '../units';

/** Lengths in the chosen unit: `len(0.01)` → `10 mm`. */
const len = (v: number) => show('length', v);

/** Points typed in the chosen length unit, in metres. */
function pointsSI(text: string): Point[] {
  return parsePoints(text).map(([x, y]) => [toSI('length', x), toSI('length', y)] as Point);
}

/** Points in metres as text in the chosen length unit. */
const pointsText = (pts: Point[]) => formatPoints(pts.map(([x, y]) => [toShown('length', x), toShown('length', y)] as Point));

/** Points typed in the chosen length unit, first `initial` (in metres). */
const usePointsText = (initial: Point[]) => useUnitText(['length'], () => pointsText(initial));

function describeObject(s: ObjectSpec): string {
  switch (s.shape) {
    case 'disc':
      return `disc r = ${len(s.radius)}`;
    case 'rectangle':
      return `rectangle ${fmt(toShown('length', s.width))} × ${len(s.height)}`;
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
    `r_F = ${len(f.radius)}`,
    f.friction !== undefined ? `μ_c = ${formatFriction(f.friction)}` : '',
    f.tip ? `${f.tip} tips` : '',
  ]
    .filter(Boolean)
    .join(', ');
  if (m.kind === 'chuck') {
    const p = [
      m.l0 !== undefined ? `l0 = ${len(m.l0)}` : 'l0 searched',
      m.l_dot !== undefined ? `l̇ = ${show('speed', m.l_dot)}` : 'l̇ searched',
      m.theta_dot !== undefined ? `θ̇ = ${show('angular-speed', m.theta_dot)}` : 'θ̇ searched',
      ...(m.l_final !== undefined ? [`l_final = ${len(m.l_final)}`] : []),
    ];
    return `chuck, ${m.fingers} fingers, ${r}; ${p.join(', ')}`;
  }
  return `linear, ${m.fingers.length} fingers, ${r}${m.duration ? `, ${fmt(m.duration)} s` : ''}`;
}

function describeRa(s: ErrorRegionSpec): string {
  switch (s.shape) {
    case 'disc':
      return `disc r = ${len(s.radius)} at (${fmt(toShown('length', s.center[0]))}, ${len(s.center[1])})`;
    case 'polygon':
      return `polygon, ${s.vertices.length} vertices`;
    case 'box': {
      const range = (q: Quantity, r: Point) => `${r.map((v) => fmt(toShown(q, v))).join('…')} ${unitOf(q)}`;
      return `box x ${range('length', s.x)}, y ${range('length', s.y)}${s.theta ? `, θ ${range('angle', s.theta)}` : ''}`;
    }
    default:
      return JSON.stringify(s);
  }
}

function describeSpace(s: SpaceSpec): string {
  return Object.entries(s)
    .map(([k, r]) => {
      const q = paramQuantity(k);
      const u = unitOf(q);
      return `${k} ∈ [${fmt(toShown(q, r.min))}, ${fmt(toShown(q, r.max))}]${u ? ` ${u}` : ''} step ${show(q, r.step)}`;
    })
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

/** A form that stores a named specification: the document is `{name, spec}`, `build` making the spec. */
function StoreForm<S>({ build, onCreated, ...form }: Omit<NamedFormProps<unknown>, 'build' | 'onSent'> & { build: () => S; onCreated: () => void }) {
  return <NamedForm {...form} build={() => ({ spec: build() })} onSent={onCreated} />;
}

/** A polygon drawn by clicking on a plot in mm: each click adds a vertex. */
function PolygonDrawer({ points, onChange, label }: { points: Point[]; onChange: (p: Point[]) => void; label: string }) {
  const [extent, setExtent] = useState(50);
  // Clicks may come faster than the plot re-renders: add to the latest vertices, not a render's copy.
  const latest = useRef(points);
  latest.current = points;
  const units = useUnits();
  // The extent is chosen in mm; the plot is drawn in the chosen length unit.
  const k = factor('length', units);
  const half = (extent / 1000) * k;
  const render = (width: number) => {
    const w = Math.min(width, 420);
    const mm = points.map(([x, y]) => ({ x: x * k, y: y * k }));
    const closed = mm.length > 2 ? [...mm, mm[0]] : mm;
    return Plot.plot({
      width: w,
      aspectRatio: 1,
      marginLeft: 44,
      x: { domain: [-half, half], label: ul('x', 'length', units), grid: true },
      y: { domain: [-half, half], label: ul('y', 'length', units), grid: true },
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
      if (!p || Math.abs(p.x) > half || Math.abs(p.y) > half) return;
      // Rounded to 1 mm, in metres.
      const r = (v: number) => Math.round((v / k) * 1000) / 1000;
      latest.current = [...latest.current, [r(p.x), r(p.y)]];
      onChange(latest.current);
    });
  };
  return (
    <div class="drawer">
      <PlotBox label={label} render={render} deps={[points, extent, k]} onPlot={onPlot} class="draw-plot" />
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

/** The media type of a drawing file by its extension, or null. */
function drawingType(file: File): string | null {
  const name = file.name.toLowerCase();
  if (name.endsWith('.svg')) return 'image/svg+xml';
  if (name.endsWith('.dxf')) return 'application/dxf';
  return null;
}

/**
 * An object from a CAD drawing (SVG or DXF): the service outlines it, the simplified polygon is drawn
 * over the flattened original, and only then is it stored.
 */
function DrawingUpload({ onCreated }: { onCreated: () => void }) {
  const [file, setFile] = useState<File | null>(null);
  const [units, setUnitsText] = useState('mm');
  const [tolerance, setTolerance] = useState('0.0001');
  const [name, setName] = useState('');
  const [preview, setPreview] = useState<PartPreview | null>(null);
  const [error, setError] = useState<string | null>(null);
  const [stored, setStored] = useState<string | null>(null);
  const shownUnits = useUnits();
  const k = factor('length', shownUnits);
  const query = () => ({ units, tolerance, name: name || undefined });
  const send = async (path: string, f: File) => {
    const contentType = drawingType(f);
    if (!contentType) throw new Error('choose an .svg or .dxf file');
    return request<unknown>('POST', path, { raw: { data: f, contentType }, query: query() });
  };
  const outline = async (f: File | null) => {
    setPreview(null);
    setError(null);
    setStored(null);
    if (!f) return;
    try {
      setPreview((await send('/api/objects/preview', f)) as PartPreview);
    } catch (e) {
      setError(messageOf(e));
    }
  };
  const store = async () => {
    if (!file) return;
    try {
      const s = (await send('/api/objects', file)) as Stored<ObjectSpec>;
      setStored(`Object stored (${shortId(s.id)}).`);
      onCreated();
    } catch (e) {
      setError(messageOf(e));
    }
  };
  const render = (width: number) => {
    if (!preview || preview.object.shape !== 'polygon') return null;
    const ring = (pts: Point[]) => [...pts, pts[0]].map(([x, y]) => ({ x: x * k, y: y * k }));
    const original = ring(preview.flattened);
    const simplified = ring(preview.object.vertices);
    return Plot.plot({
      width: Math.min(width, 480),
      aspectRatio: 1,
      marginLeft: 44,
      x: { label: ul('x', 'length', shownUnits), grid: true },
      y: { label: ul('y', 'length', shownUnits), grid: true },
      marks: [
        Plot.line(original, { x: 'x', y: 'y', stroke: '#90a4ae', strokeWidth: 3 }),
        Plot.line(simplified, { x: 'x', y: 'y', stroke: '#e65100', strokeWidth: 1 }),
        Plot.dot(simplified.slice(0, -1), { x: 'x', y: 'y', fill: '#e65100', r: 2 }),
      ],
    });
  };
  const o = preview?.outline;
  return (
    <form
      class="card"
      aria-label="Object from a drawing"
      onSubmit={(e) => {
        e.preventDefault();
        void store();
      }}
    >
      <h3>Object from a drawing</h3>
      <div class="row">
        <label>
          SVG or DXF file
          <input
            type="file"
            accept=".svg,.dxf,image/svg+xml,application/dxf"
            onChange={(e) => {
              const f = e.currentTarget.files?.[0] ?? null;
              setFile(f);
              void outline(f);
            }}
          />
        </label>
        <label>
          Unit if the drawing has none
          <select value={units} onChange={(e) => setUnitsText(e.currentTarget.value)}>
            {['mm', 'cm', 'm', 'in'].map((u) => (
              <option key={u} value={u}>
                {u}
              </option>
            ))}
          </select>
        </label>
        <label>
          Tolerance [m]
          <input inputMode="decimal" value={tolerance} onInput={(e) => setTolerance(e.currentTarget.value)} />
        </label>
        <label>
          Name of the drawn object
          <input value={name} onInput={(e) => setName(e.currentTarget.value)} />
        </label>
      </div>
      <div class="form-actions">
        <button type="button" class="secondary small" disabled={!file} onClick={() => void outline(file)}>
          Outline again
        </button>
        <button type="submit" disabled={!preview}>
          Store drawn object
        </button>
      </div>
      {error && (
        <p class="error-note" role="alert">
          {error}
        </p>
      )}
      {stored && <p role="status">{stored}</p>}
      {o && (
        <p class="hint">
          {o.vertices} vertices within {len(o.hausdorff)} of the drawing (tolerance {len(o.tolerance)}), area{' '}
          {fmt(o.area * 1e6)} mm², unit {o.units === 'drawing' ? 'from the drawing' : o.units}
          {o.holes > 0 && `; ${o.holes} hole(s): the polygon is the outer footprint, the floor pressure is taken as uniform over it`}
          . Grey: the drawing, flattened; orange: the polygon stored.
        </p>
      )}
      {preview && <PlotBox label="Outline preview" render={render} deps={[preview, k]} />}
    </form>
  );
}

function ObjectForm({ onCreated }: { onCreated: () => void }) {
  const [shape, setShape] = useState<'disc' | 'rectangle' | 'polygon'>('disc');
  const units = useUnits();
  const [radius, setRadius] = useQuantity('length', 0.01);
  const [width, setWidth] = useQuantity('length', 0.06);
  const [height, setHeight] = useQuantity('length', 0.02);
  const [vertices, setVertices] = usePointsText([
    [-0.02, -0.01],
    [0.02, -0.01],
    [0.0, 0.02],
  ]);
  const [drawError, setDrawError] = useState<string | null>(null);
  let drawn: Point[] = [];
  try {
    drawn = pointsSI(vertices);
  } catch {
    drawn = [];
  }
  const L = unitOf('length', units);
  const build = (): ObjectSpec => {
    if (shape === 'disc') return { shape, radius: siOf('length', radius) };
    if (shape === 'rectangle') return { shape, width: siOf('length', width), height: siOf('length', height) };
    return { shape, vertices: pointsSI(vertices) };
  };
  return (
    <>
      <StoreForm
        path="/api/objects"
        label="New object"
        heading="New object"
        submitLabel="Store object"
        success="Object stored."
        build={build}
        onCreated={onCreated}
      >
        <SelectField
          label="Shape"
          pointer="/spec/shape"
          value={shape}
          onChange={setShape}
          options={{ disc: 'disc', rectangle: 'rectangle', polygon: 'polygon' }}
        />
        {shape === 'disc' && (
          <TextField label={`Radius [${L}]`} pointer="/spec/radius" inputMode="decimal" value={radius} onInput={setRadius} />
        )}
        {shape === 'rectangle' && (
          <div class="row">
            <TextField label={`Width along X_O [${L}]`} pointer="/spec/width" inputMode="decimal" value={width} onInput={setWidth} />
            <TextField label={`Height [${L}]`} pointer="/spec/height" inputMode="decimal" value={height} onInput={setHeight} />
          </div>
        )}
        {shape === 'polygon' && (
          <>
            <Field
              label={`Vertices [${L}], one “x, y” per line, counter-clockwise`}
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
                setVertices(pointsText(p));
                setDrawError(null);
              }}
            />
          </>
        )}
      </StoreForm>
      <DrawingUpload onCreated={onCreated} />
    </>
  );
}

/** The columns of a linear hand's fingers: x, y, vx, vy. */
const LINEAR_COLUMNS: Quantity[] = ['length', 'length', 'speed', 'speed'];

function HandForm({ onCreated }: { onCreated: () => void }) {
  const units = useUnits();
  const [radius, setRadius] = useQuantity('length', 0.005);
  const [kind, setKind] = useState<'chuck' | 'linear'>('chuck');
  const [fingers, setFingers] = useState('3');
  // Fig. 4's chuck.
  const [l0, setL0] = useQuantity('length', 0.03);
  const [lDot, setLDot] = useQuantity('speed', -0.001875);
  const [thetaDot, setThetaDot] = useQuantity('angular-speed', Math.PI / 4);
  const [lFinal, setLFinal] = useQuantity('length', null);
  const [linear, setLinear] = useUnitText(LINEAR_COLUMNS, () =>
    [
      [0.03, -0.0225, -0.004, 0.003],
      [0.0525, -0.0075, -0.007, 0.001],
      [-0.03, 0.0225, 0.004, -0.003],
      [-0.0525, 0.0075, 0.007, -0.001],
    ]
      .map((r) => r.map((v, i) => +toShown(LINEAR_COLUMNS[i], v).toPrecision(12)).join(', '))
      .join('\n'),
  );
  const [duration, setDuration] = useState('2.5');
  const [friction, setFriction] = useState('');
  const [tip, setTip] = useState('');
  const opt = (q: Quantity, s: string) => (s.trim() === '' ? undefined : siOf(q, s));
  const L = unitOf('length', units);
  const build = (): HandSpec => {
    // Blank friction and label are left out of the document: frictionless, unlabelled tips as before.
    const fingerDoc: FingersSpec = { radius: siOf('length', radius) };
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
          l0: opt('length', l0),
          l_dot: opt('speed', lDot),
          theta_dot: opt('angular-speed', thetaDot),
          l_final: opt('length', lFinal),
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
          const [x, y, vx, vy] = v.map((c, j) => toSI(LINEAR_COLUMNS[j], c));
          return { start: [x, y] as Point, velocity: [vx, vy] as Point };
        });
      spec = { fingers: fingerDoc, motion: { kind, fingers: rows, duration: opt('time', duration) } };
    }
    return spec;
  };
  return (
    <StoreForm path="/api/hands" label="New hand" heading="New hand" submitLabel="Store hand" success="Hand stored." build={build} onCreated={onCreated}>
      <div class="row">
        <TextField
          label={`Finger radius r_F [${L}]`}
          pointer="/spec/fingers/radius"
          inputMode="decimal"
          value={radius}
          onInput={setRadius}
        />
        <SelectField
          label="Motion"
          pointer="/spec/motion/kind"
          value={kind}
          onChange={setKind}
          options={{ chuck: 'chuck (closing spiral)', linear: 'linear (straight lines)' }}
        />
      </div>
      <div class="row">
        <TextField
          label="Fingertip friction μ_c"
          pointer="/spec/fingers/friction"
          deep
          hint="blank: 0 (frictionless); one number, or one per finger separated by commas"
          inputMode="decimal"
          placeholder="0"
          value={friction}
          onInput={setFriction}
        />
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
            <TextField label="Fingers" pointer="/spec/motion/fingers" inputMode="numeric" value={fingers} onInput={setFingers} />
            <TextField
              label={ul('l0', 'length', units)}
              pointer="/spec/motion/l0"
              hint="blank: searched"
              inputMode="decimal"
              value={l0}
              onInput={setL0}
            />
          </div>
          <div class="row">
            <TextField
              label={ul('l_dot', 'speed', units)}
              pointer="/spec/motion/l_dot"
              hint="blank: searched"
              inputMode="decimal"
              value={lDot}
              onInput={setLDot}
            />
            <TextField
              label={ul('theta_dot', 'angular-speed', units)}
              pointer="/spec/motion/theta_dot"
              hint="blank: searched"
              inputMode="decimal"
              value={thetaDot}
              onInput={setThetaDot}
            />
          </div>
          <TextField
            label={ul('l_final', 'length', units)}
            pointer="/spec/motion/l_final"
            hint="blank: r_O + r_F for a disc"
            inputMode="decimal"
            value={lFinal}
            onInput={setLFinal}
          />
        </>
      ) : (
        <>
          <Field label={`Fingers [${L}, ${unitOf('speed', units)}]: one “x, y, vx, vy” per line`} pointer="/spec/motion/fingers" deep>
            {(a) => <textarea {...a} rows={5} value={linear} onInput={(e) => setLinear(e.currentTarget.value)} />}
          </Field>
          <TextField label="Duration [s]" pointer="/spec/motion/duration" inputMode="decimal" value={duration} onInput={setDuration} />
        </>
      )}
      <p class="hint">Leave chuck parameters blank to search over them in a strategy space.</p>
    </StoreForm>
  );
}

function RaForm({ onCreated }: { onCreated: () => void }) {
  const [shape, setShape] = useState<'disc' | 'polygon' | 'box'>('disc');
  const units = useUnits();
  // Section V-C's R_a: a disc of radius 10 mm about the goal.
  const [cx, setCx] = useQuantity('length', 0);
  const [cy, setCy] = useQuantity('length', 0);
  const [radius, setRadius] = useQuantity('length', 0.01);
  const [vertices, setVertices] = usePointsText([
    [-0.005, -0.005],
    [0.005, -0.005],
    [0.005, 0.005],
    [-0.005, 0.005],
  ]);
  const [x, setX] = usePointsText([[-0.005, 0.005]]);
  const [y, setY] = usePointsText([[-0.005, 0.005]]);
  const [theta, setTheta] = useUnitText(['angle'], '');
  const pair = (q: Quantity, s: string) => s.split(/[,\s]+/).filter(Boolean).map((v) => siOf(q, v)) as Point;
  const L = unitOf('length', units);
  const build = (): ErrorRegionSpec => {
    if (shape === 'disc') return { shape, center: [siOf('length', cx), siOf('length', cy)], radius: siOf('length', radius) };
    if (shape === 'polygon') return { shape, vertices: pointsSI(vertices) };
    return { shape, x: pair('length', x), y: pair('length', y), ...(theta.trim() ? { theta: pair('angle', theta) } : {}) };
  };
  return (
    <StoreForm
      path="/api/error-regions"
      label="New error region"
      heading="New error region R_a"
      submitLabel="Store R_a"
      success="Error region stored."
      build={build}
      onCreated={onCreated}
    >
      <SelectField
        label="Shape"
        pointer="/spec/shape"
        value={shape}
        onChange={setShape}
        options={{ disc: 'disc', polygon: 'polygon', box: 'box (x, y, optional θ)' }}
      />
      {shape === 'disc' && (
        <div class="row three">
          <TextField
            label={`Centre x [${L}]`}
            pointer={['/spec/center', '/spec/center/0']}
            inputMode="decimal"
            value={cx}
            onInput={setCx}
          />
          <TextField label={`Centre y [${L}]`} pointer="/spec/center/1" inputMode="decimal" value={cy} onInput={setCy} />
          <TextField label={`Radius [${L}]`} pointer="/spec/radius" inputMode="decimal" value={radius} onInput={setRadius} />
        </div>
      )}
      {shape === 'polygon' && (
        <Field label={`Vertices [${L}], one “x, y” per line`} pointer="/spec/vertices" deep>
          {(a) => <textarea {...a} rows={5} value={vertices} onInput={(e) => setVertices(e.currentTarget.value)} />}
        </Field>
      )}
      {shape === 'box' && (
        <div class="row three">
          <TextField label={`x range “min, max” [${L}]`} pointer="/spec/x" deep value={x} onInput={setX} />
          <TextField label={`y range [${L}]`} pointer="/spec/y" deep value={y} onInput={setY} />
          <TextField label={`θ range [${unitOf('angle', units)}] (optional)`} pointer="/spec/theta" deep value={theta} onInput={setTheta} />
        </div>
      )}
    </StoreForm>
  );
}

const PARAMS = ['l0', 'l_dot', 'theta_dot', 'l_final', 'speed_scale', 'approach'];

/** The numbers of a row of a strategy space, in the order typed. */
const SPACE_BOUNDS = ['min', 'max', 'step'] as const;

interface SpaceRow {
  param: string;
  /** Typed in `units`, in the parameter's quantity. */
  min: string;
  max: string;
  step: string;
  units: Units;
}

/** A row of SI values as typed in the current units. */
function spaceRow(param: string, min: number, max: number, step: number): SpaceRow {
  const q = paramQuantity(param);
  return { param, min: inputText(q, min), max: inputText(q, max), step: inputText(q, step), units: getUnits() };
}

function SpaceForm({ onCreated }: { onCreated: () => void }) {
  const units = useUnits();
  // Fig. 16's space.
  const [stored, setRows] = useState<SpaceRow[]>(() => [
    spaceRow('l_dot', -0.003, -0.001, 0.0002),
    spaceRow('theta_dot', 0, Math.PI / 2, Math.PI / 12),
    spaceRow('l0', 0.02, 0.04, 0.002),
  ]);
  // As typed, shown in the current units.
  const rows = stored.map((r) => {
    const c = (t: string) => convertText(t, [paramQuantity(r.param)], r.units, units);
    return { ...r, min: c(r.min), max: c(r.max), step: c(r.step), units };
  });
  const update = (i: number, patch: Partial<SpaceRow>) => setRows(rows.map((r, k) => (k === i ? { ...r, ...patch } : r)));
  const build = (): SpaceSpec => {
    const spec: SpaceSpec = {};
    for (const r of rows) {
      const q = paramQuantity(r.param);
      spec[r.param] = { min: siOf(q, r.min), max: siOf(q, r.max), step: siOf(q, r.step) };
    }
    return spec;
  };
  return (
    <StoreForm
      path="/api/spaces"
      label="New strategy space"
      heading="New strategy space"
      submitLabel="Store space"
      success="Strategy space stored."
      build={build}
      onCreated={onCreated}
    >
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
          {SPACE_BOUNDS.map((k) => (
            <TextField
              key={k}
              label={k}
              hint={unitOf(paramQuantity(r.param), units) || 'no unit'}
              inputMode="decimal"
              value={r[k]}
              onInput={(text) => update(i, { [k]: text })}
            />
          ))}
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
        onClick={() =>
          setRows([...rows, { param: PARAMS.find((p) => !rows.some((r) => r.param === p)) ?? 'l0', min: '', max: '', step: '', units }])
        }
      >
        Add parameter
      </button>
      <p class="hint">
        Units: l0, l_final in {unitOf('length', units)}; l_dot in {unitOf('speed', units)}; theta_dot in{' '}
        {unitOf('angular-speed', units)}; approach in s; speed_scale a factor. Changing a row's parameter keeps its numbers.
      </p>
    </StoreForm>
  );
}

type Tab = 'objects' | 'hands' | 'error-regions' | 'spaces';

/** A kind of stored specification: its tab, the form that stores one, and the list of them. */
interface SpecKind<S> {
  /** The collection in the API (`/api/{key}`), and the tab's `?tab=`. */
  key: Tab;
  label: string;
  /** The list's title, when it is not the tab's label. */
  title?: string;
  /** What a Delete button calls one. */
  noun: string;
  Form: ComponentType<{ onCreated: () => void }>;
  /** A method, so that a kind of any specification fits the list of kinds. */
  describe(s: S): string;
}

const TABS: SpecKind<unknown>[] = [
  { key: 'objects', label: 'Objects', noun: 'object', Form: ObjectForm, describe: describeObject },
  { key: 'hands', label: 'Hands', noun: 'hand', Form: HandForm, describe: describeHand },
  { key: 'error-regions', label: 'Error regions R_a', title: 'Error regions', noun: 'error region', Form: RaForm, describe: describeRa },
  { key: 'spaces', label: 'Strategy spaces', noun: 'space', Form: SpaceForm, describe: describeSpace },
];

/** A kind's form beside its list, the list reloaded when the form stores one. */
function SpecPanel<S>({ kind }: { kind: SpecKind<S> }) {
  const [refresh, setRefresh] = useState(0);
  return (
    <>
      <section class="card">
        <kind.Form onCreated={() => setRefresh((r) => r + 1)} />
      </section>
      <ListView<Stored<S>>
        title={kind.title ?? kind.label}
        path={`/api/${kind.key}`}
        refresh={refresh}
        filters={[{ param: 'name', label: 'Name contains' }]}
        columns={specColumns(kind.describe)}
        actions={(i, reload) => (
          <DeleteButton path={`/api/${kind.key}/${i.id}`} reload={reload} what={`${kind.noun} ${i.name || shortId(i.id)}`} />
        )}
      />
    </>
  );
}

export function SpecsPage() {
  const initial = (new URLSearchParams(location.search).get('tab') as Tab) || 'objects';
  const [tab, setTab] = useState<Tab>(TABS.some((t) => t.key === initial) ? initial : 'objects');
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
        {/* Keyed by the tab: a list's page and filter are its own, not carried to the next kind. */}
        <SpecPanel key={tab} kind={TABS.find((t) => t.key === tab) ?? TABS[0]} />
      </div>
    </>
  );
}
