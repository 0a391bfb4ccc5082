// The figures, drawn by Observable Plot in the chosen length unit (mm like the paper, or m: units.ts): region cells by outcome with the
// boundary, R_a and finger paths (Figs. 9, 11, 17), a replay frame, search progress (Fig. 16), the
// parameter-space scatter, and bench outcomes over the simulated boundary (Fig. 14).

import * as Plot from '@observablehq/plot';
import type { CalibrationResult, CertificateChange, CheckedOutcome, Contact, Geometry, GridResult, Point, RegionResult, Trial } from './types';
import { factor, label as ul, paramQuantity, toShown, unitOf } from './units';

/** Plot units per metre: the chosen length unit, read when a figure is drawn. */
const L = () => factor('length');

export const OUTCOMES = [
  { letter: 'G', name: 'grasped', color: '#66bb6a' },
  { letter: 'E', name: 'escaped', color: '#eceff1' },
  { letter: 'I', name: 'interference', color: '#9e9e9e' },
  { letter: 'J', name: 'jammed', color: '#ffa726' },
  { letter: 'T', name: 'timeout', color: '#ab47bc' },
] as const;

/**
 * Contact modes of frictional fingertips, one colour each wherever the dashboard draws or lists them
 * (replay arrows and cones, legend, contact tables). Chosen apart from the fingers' blue, the object's
 * orange, the goal's green and R_a's pink.
 */
export const CONTACT_MODES = [
  { mode: 'sticking', color: '#00897b', label: 'sticking: no slip, force inside the cone' },
  { mode: 'sliding', color: '#8e24aa', label: 'sliding: force on the cone’s edge' },
  { mode: 'separating', color: '#90a4ae', label: 'separating: touching, no force' },
] as const;

export const modeColor = (mode: string): string => CONTACT_MODES.find((m) => m.mode === mode)?.color ?? '#90a4ae';

/** The centre of friction's mark. */
export const COF_COLOR = '#263238';

const OUTCOME_BY_LETTER: Record<string, string> = Object.fromEntries(OUTCOMES.map((o) => [o.letter, o.name]));

export const outcomeName = (letter: string) => OUTCOME_BY_LETTER[letter] ?? letter;

export interface Cell {
  /** Centre in the chosen length unit. */
  x: number;
  y: number;
  /** Centre in m (what the API takes). */
  xm: number;
  ym: number;
  letter: string;
  outcome: string;
}

/** The cells of one orientation layer (2-D regions have one). */
export function cellsOf(result: RegionResult, layer = 0): Cell[] {
  const rows = result.layers ? result.layers[layer] ?? [] : result.rows ?? [];
  const { x0, y0, step } = result.grid;
  const cells: Cell[] = [];
  rows.forEach((row, k) => {
    for (let i = 0; i < row.length; i++) {
      const xm = x0 + i * step;
      const ym = y0 + k * step;
      cells.push({ x: xm * L(), y: ym * L(), xm, ym, letter: row[i], outcome: outcomeName(row[i]) });
    }
  });
  return cells;
}

export function layerCount(result: RegionResult): number {
  return result.layers?.length ?? 1;
}

export function layerTheta(result: RegionResult, layer: number): number {
  return (result.theta0 ?? 0) + layer * (result.theta_step ?? 0);
}

/** Polylines as rows {x, y, z} in plot units for a line mark (z separates the lines). */
function polylines(lines: Point[][], tag = ''): { x: number; y: number; z: string }[] {
  return lines.flatMap((line, j) => line.map(([x, y]) => ({ x: x * L(), y: y * L(), z: `${tag}${j}` })));
}

function circle(cx: number, cy: number, r: number, n = 48): Point[] {
  return Array.from({ length: n + 1 }, (_, k) => {
    const a = (2 * Math.PI * k) / n;
    return [cx + r * Math.cos(a), cy + r * Math.sin(a)] as Point;
  });
}

/** The marks of a hand and object: finger paths (dashed), start (solid) and end (open) finger discs. */
export function handMarks(geometry: Geometry, opts: { object?: boolean } = {}): Plot.Markish[] {
  const paths = geometry.finger_paths;
  const starts = paths.map((p) => p[0]);
  const ends = paths.map((p) => p[p.length - 1]);
  const r = geometry.finger_radius;
  return [
    opts.object !== false
      ? Plot.line(polylines([geometry.object], 'o'), { x: 'x', y: 'y', z: 'z', stroke: '#37474f', strokeWidth: 1 })
      : null,
    Plot.line(polylines(paths, 'p'), {
      x: 'x',
      y: 'y',
      z: 'z',
      stroke: '#1565c0',
      strokeOpacity: 0.7,
      strokeDasharray: '3,3',
    }),
    Plot.line(polylines(starts.map(([x, y]) => circle(x, y, r)), 's'), {
      x: 'x',
      y: 'y',
      z: 'z',
      stroke: '#0d47a1',
      fill: '#0d47a1',
      fillOpacity: 0.35,
    }),
    Plot.line(polylines(ends.map(([x, y]) => circle(x, y, r)), 'e'), {
      x: 'x',
      y: 'y',
      z: 'z',
      stroke: '#0d47a1',
      strokeWidth: 1.2,
    }),
    Plot.dot(starts, { x: (p: Point) => p[0] * L(), y: (p: Point) => p[1] * L(), r: 2.5, fill: '#0d47a1' }),
    Plot.dot(ends, { x: (p: Point) => p[0] * L(), y: (p: Point) => p[1] * L(), r: 2.5, stroke: '#0d47a1', fill: 'white' }),
  ];
}

/**
 * R_a: dashed pink, as in the exported figures (RA_PINK in src/plot/mod.rs, dashes of 8 and 5), drawn over
 * the object's dark solid outline so that the two stay apart where they coincide.
 */
export const RA_COLOR = '#d81b60';

export function raMark(ra: Point[] | null | undefined): Plot.Markish {
  if (!ra) return null;
  return Plot.line(polylines([ra], 'ra'), {
    x: 'x',
    y: 'y',
    z: 'z',
    stroke: RA_COLOR,
    strokeWidth: 2.5,
    strokeDasharray: '8,5',
    className: 'ra-outline',
    ariaDescription: 'R_a',
  });
}

export interface RegionPlotOptions {
  result: RegionResult;
  geometry?: Geometry | null;
  layer?: number;
  width: number;
  /** Show the hand (finger paths, start and end). */
  hand?: boolean;
  title?: string;
  /** Failing R_a points are marked with crosses. */
  failures?: boolean;
  extra?: Plot.Markish[];
  /** Interactive: a pointer tip over the cells, whose value the plot reports on input. */
  interactive?: boolean;
}

/** The region figure (Fig. 9 / 11 / 17): an SVG figure whose `value` is the hovered cell. */
export function regionPlot(o: RegionPlotOptions): (SVGSVGElement | HTMLElement) & Plot.Plot {
  const layer = o.layer ?? 0;
  const cells = cellsOf(o.result, layer);
  const h = (o.result.grid.step * L()) / 2;
  const boundary = o.result.boundaries ? o.result.boundaries[layer] ?? [] : o.result.boundary ?? [];
  const theta = layerTheta(o.result, layer);
  const failures = (o.result.ra_failures ?? []).filter(
    (p) => p.length < 3 || Math.abs(p[2] - theta) < 1e-9,
  );
  const changes = (o.result.certificate?.changes ?? []).filter(
    (c) => c.theta === undefined || Math.abs(c.theta - theta) < 1e-9,
  );
  const g = o.geometry;
  const marks: Plot.Markish[] = [
    Plot.rect(cells, {
      x1: (d: Cell) => d.x - h,
      x2: (d: Cell) => d.x + h,
      y1: (d: Cell) => d.y - h,
      y2: (d: Cell) => d.y + h,
      fill: 'outcome',
      inset: 0,
    }),
    Plot.line(polylines(boundary, 'b'), { x: 'x', y: 'y', z: 'z', stroke: 'black', strokeWidth: 1.5 }),
    g && o.hand !== false ? handMarks(g) : null,
    g && layer === layerIndexOfZero(o.result) ? raMark(g.ra) : null,
    o.failures !== false && failures.length
      ? Plot.dot(failures, {
          x: (p: number[]) => p[0] * L(),
          y: (p: number[]) => p[1] * L(),
          symbol: 'times',
          stroke: '#c62828',
          r: 3,
        })
      : null,
    // Cells whose outcome the time-step certificate changed (or that never agreed): ringed.
    changes.length
      ? Plot.dot(changes, {
          x: (c: CertificateChange) => c.x * L(),
          y: (c: CertificateChange) => c.y * L(),
          r: 4,
          stroke: (c: CertificateChange) => (c.agreed ? '#6a1b9a' : '#ff6f00'),
          strokeWidth: 1.5,
          fill: 'none',
        })
      : null,
    ...(o.extra ?? []),
  ];
  if (o.interactive) {
    marks.push(
      Plot.tip(
        cells,
        Plot.pointer({
          x: 'x',
          y: 'y',
          maxRadius: 20,
          title: (d: Cell) => `${d.outcome}\nx = ${+d.x.toPrecision(6)} ${unitOf('length')}\ny = ${+d.y.toPrecision(6)} ${unitOf('length')}`,
        }),
      ),
    );
  }
  return Plot.plot({
    width: o.width,
    aspectRatio: 1,
    title: o.title,
    marginLeft: 44,
    marginBottom: 36,
    x: { label: ul('x', 'length'), nice: false },
    y: { label: ul('y', 'length'), nice: false },
    color: {
      type: 'ordinal',
      domain: OUTCOMES.map((x) => x.name),
      range: OUTCOMES.map((x) => x.color),
      legend: true,
    },
    marks,
  });
}

/** The layer whose theta is closest to 0 (where R_a's outline is drawn). */
export function layerIndexOfZero(result: RegionResult): number {
  if (!result.layers || !result.theta_step) return 0;
  const k = Math.round(-(result.theta0 ?? 0) / result.theta_step);
  return Math.max(0, Math.min(result.layers.length - 1, k));
}

/** The domain in plot units that holds the region, the hand and the object, for a stable replay frame. */
export function extentOf(result: RegionResult | null, geometry: Geometry): { x: Point; y: Point } {
  const xs: number[] = [];
  const ys: number[] = [];
  const add = (p: Point) => {
    xs.push(p[0] * L());
    ys.push(p[1] * L());
  };
  geometry.finger_paths.flat().forEach(add);
  geometry.object.forEach(add);
  if (result) {
    const { x0, y0, step, nx, ny } = result.grid;
    add([x0, y0]);
    add([x0 + (nx - 1) * step, y0 + (ny - 1) * step]);
  }
  const r = geometry.finger_radius * L();
  return {
    x: [Math.min(...xs) - r, Math.max(...xs) + r],
    y: [Math.min(...ys) - r, Math.max(...ys) + r],
  };
}

export interface FrameOptions {
  geometry: Geometry;
  /** Object outline at this instant (m). */
  object: Point[];
  fingers: Point[];
  /** The path the object's centre has taken so far (m). */
  trace: Point[];
  domain: { x: Point; y: Point };
  width: number;
  t: number;
  /** This sample's contacts, drawn as force arrows with their friction cones when `forceScale` is set. */
  contacts?: Contact[];
  /** Metres of arrow per newton. */
  forceScale?: number;
  /** The centre of friction in the world frame (m) at this instant. */
  cof?: Point | null;
}

/**
 * The force marks of one sample: per contact with force, the arrow f_n n + f_t t (t = n turned +90°,
 * from the contact point into the object) and the friction cone as a translucent triangle whose edges
 * f_n (n ± mu_c t) are scaled like the arrow, so a sliding force lies on an edge and a sticking one
 * inside; separating contacts are open dots.
 */
function contactMarks(contacts: Contact[], scale: number): Plot.Markish[] {
  const pressed = contacts.filter((c) => c.mode !== 'separating' && c.force > 0);
  const apart = contacts.filter((c) => !(c.mode !== 'separating' && c.force > 0));
  const tip = (c: Contact, a: number, b: number): Point => {
    const [nx, ny] = c.normal;
    const [tx, ty] = [-ny, nx];
    return [c.point[0] + scale * (a * nx + b * tx), c.point[1] + scale * (a * ny + b * ty)];
  };
  const marks: Plot.Markish[] = [];
  for (const { mode, color } of CONTACT_MODES) {
    if (mode === 'separating') continue;
    const these = pressed.filter((c) => c.mode === mode);
    if (!these.length) continue;
    const cones = these
      .filter((c) => c.friction > 0)
      .map((c) => [c.point, tip(c, c.force, c.friction * c.force), tip(c, c.force, -c.friction * c.force), c.point] as Point[]);
    marks.push(
      Plot.line(polylines(cones, `cone-${mode}`), {
        x: 'x',
        y: 'y',
        z: 'z',
        stroke: color,
        strokeWidth: 1.2,
        strokeDasharray: '4,3',
        fill: color,
        fillOpacity: 0.18,
        className: `cone-${mode}`,
        ariaDescription: `${mode} friction cones`,
      }),
      Plot.arrow(these, {
        x1: (c: Contact) => c.point[0] * L(),
        y1: (c: Contact) => c.point[1] * L(),
        x2: (c: Contact) => tip(c, c.force, c.tangent_force)[0] * L(),
        y2: (c: Contact) => tip(c, c.force, c.tangent_force)[1] * L(),
        stroke: color,
        strokeWidth: 2.2,
        headLength: 9,
        className: `force-${mode}`,
        ariaDescription: `${mode} contact forces`,
      }),
    );
  }
  if (apart.length) {
    marks.push(
      Plot.dot(apart, {
        x: (c: Contact) => c.point[0] * L(),
        y: (c: Contact) => c.point[1] * L(),
        r: 3.5,
        stroke: modeColor('separating'),
        strokeWidth: 1.5,
        fill: 'white',
        className: 'contact-separating',
        ariaDescription: 'separating contacts',
      }),
    );
  }
  return marks;
}

/** One frame of a replayed grasp. */
export function replayFrame(o: FrameOptions): (SVGSVGElement | HTMLElement) & Plot.Plot {
  const r = o.geometry.finger_radius;
  return Plot.plot({
    width: o.width,
    aspectRatio: 1,
    marginLeft: 44,
    marginBottom: 36,
    x: { label: ul('x', 'length'), domain: o.domain.x },
    y: { label: ul('y', 'length'), domain: o.domain.y },
    marks: [
      Plot.frame({ stroke: '#cfd8dc' }),
      Plot.line(polylines(o.geometry.finger_paths, 'p'), {
        x: 'x',
        y: 'y',
        z: 'z',
        stroke: '#90caf9',
        strokeDasharray: '3,3',
      }),
      Plot.line(polylines([o.geometry.object], 'goal'), {
        x: 'x',
        y: 'y',
        z: 'z',
        stroke: '#2e7d32',
        strokeDasharray: '2,3',
      }),
      Plot.line(polylines([o.trace], 't'), { x: 'x', y: 'y', z: 'z', stroke: '#ef6c00', strokeWidth: 1 }),
      Plot.line(polylines([o.object], 'obj'), {
        x: 'x',
        y: 'y',
        z: 'z',
        stroke: '#37474f',
        fill: '#ffcc80',
        fillOpacity: o.forceScale ? 0.55 : 0.8,
      }),
      Plot.line(polylines(o.fingers.map(([x, y]) => circle(x, y, r)), 'f'), {
        x: 'x',
        y: 'y',
        z: 'z',
        stroke: '#0d47a1',
        fill: '#1565c0',
        fillOpacity: 0.6,
      }),
      ...(o.forceScale && o.contacts ? contactMarks(o.contacts, o.forceScale) : []),
      o.cof
        ? [
            Plot.dot([o.cof], {
              x: (p: Point) => p[0] * L(),
              y: (p: Point) => p[1] * L(),
              r: 5,
              stroke: COF_COLOR,
              strokeWidth: 1.5,
              fill: 'white',
              className: 'centre-of-friction',
              ariaDescription: 'centre of friction',
            }),
            Plot.dot([o.cof], { x: (p: Point) => p[0] * L(), y: (p: Point) => p[1] * L(), r: 5, symbol: 'plus', stroke: COF_COLOR, strokeWidth: 1.5 }),
          ]
        : null,
      Plot.text([`t = ${o.t.toFixed(2)} s`], { frameAnchor: 'top-left', dx: 6, dy: 6, fontSize: 12 }),
    ],
  });
}

/** Fig. 16: the best objective 1/T so far and each trial's, against the trial number. */
/** Whole-number ticks for a trial axis (Plot would pick 1.5 for a handful of trials). */
function trialTicks(trials: Trial[]): number[] | undefined {
  const n = trials.length ? trials[trials.length - 1].index : 0;
  if (n > 12) return undefined;
  return Array.from({ length: n }, (_, i) => i + 1);
}

export function objectivePlot(trials: Trial[], width: number): (SVGSVGElement | HTMLElement) & Plot.Plot {
  let best = 0;
  const rows = trials.map((t) => {
    const obj = t.time > 0 ? 1 / t.time : 0;
    if (t.feasible && obj > best) best = obj;
    return { trial: t.index, objective: obj, best: best || null, feasible: t.feasible ? 'feasible' : 'infeasible' };
  });
  return Plot.plot({
    width,
    height: Math.max(200, Math.min(320, width * 0.5)),
    marginLeft: 50,
    // Inset: the markers of the first and last trials and of the best objective are not cut at the edges.
    x: { label: 'trial', grid: true, ticks: trialTicks(trials), tickFormat: 'd', inset: 10 },
    y: { label: 'objective 1/T [1/s]', grid: true, zero: true, nice: true, insetTop: 10 },
    color: { domain: ['feasible', 'infeasible'], range: ['#2e7d32', '#c62828'], legend: true },
    marks: [
      Plot.line(
        rows.filter((r) => r.best !== null),
        { x: 'trial', y: 'best', stroke: '#1565c0', curve: 'step-after', strokeWidth: 2 },
      ),
      Plot.dot(rows, { x: 'trial', y: 'objective', stroke: 'feasible', symbol: 'feasible', tip: true }),
    ],
  });
}

/**
 * Fig. 16: simulations per trial (bars) and in all trials (line), against the trial number; a search's
 * `evaluations` also count the tie-breaking R_g regions, which belong to no trial.
 */
export function simulationsPlot(trials: Trial[], width: number): (SVGSVGElement | HTMLElement) & Plot.Plot {
  let sum = 0;
  const rows = trials.map((t) => {
    sum += t.simulations;
    return { trial: t.index, simulations: t.simulations, total: sum };
  });
  return Plot.plot({
    width,
    height: Math.max(200, Math.min(320, width * 0.5)),
    marginLeft: 60,
    x: { label: 'trial', grid: true, ticks: trialTicks(trials), tickFormat: 'd' },
    y: { label: 'simulations: per trial (bars), in all trials (line)', grid: true, zero: true },
    marks: [
      Plot.rectY(rows, { x1: (d) => d.trial - 0.4, x2: (d) => d.trial + 0.4, y: 'simulations', fill: '#b0bec5' }),
      Plot.line(rows, { x: 'trial', y: 'total', stroke: '#6a1b9a', strokeWidth: 2 }),
      Plot.dot(rows, { x: 'trial', y: 'total', fill: '#6a1b9a', r: 2.5, tip: true }),
    ],
  });
}

/** Feasible and infeasible trials over two parameters. */
export function paramPlot(
  trials: Trial[],
  px: string,
  py: string,
  width: number,
  optimum?: Record<string, number> | null,
): (SVGSVGElement | HTMLElement) & Plot.Plot {
  // Each parameter in the chosen unit of its quantity.
  const qx = paramQuantity(px);
  const qy = paramQuantity(py);
  const rows = trials.map((t) => ({
    x: toShown(qx, t.params[px]),
    y: toShown(qy, t.params[py]),
    trial: t.index,
    T: t.time,
    status: t.feasible ? 'feasible' : 'infeasible',
  }));
  return Plot.plot({
    width,
    height: Math.max(220, Math.min(380, width * 0.7)),
    marginLeft: 60,
    // Ticks as plain numbers (a lone value would read "−3.000000").
    x: { label: ul(px, qx), grid: true, inset: 14, tickFormat: (v: number) => String(+v.toPrecision(6)) },
    y: { label: ul(py, qy), grid: true, inset: 14, tickFormat: (v: number) => String(+v.toPrecision(6)) },
    color: { domain: ['feasible', 'infeasible'], range: ['#2e7d32', '#c62828'], legend: true },
    symbol: { domain: ['feasible', 'infeasible'], range: ['circle', 'times'] },
    marks: [
      Plot.dot(rows, {
        x: 'x',
        y: 'y',
        stroke: 'status',
        symbol: 'status',
        r: 4,
        channels: { trial: 'trial', T: 'T' },
        tip: true,
      }),
      optimum && optimum[px] !== undefined && optimum[py] !== undefined
        ? Plot.dot([optimum], { x: (o: Record<string, number>) => toShown(qx, o[px]), y: (o: Record<string, number>) => toShown(qy, o[py]), r: 9, stroke: '#f9a825', strokeWidth: 2.5 })
        : null,
    ],
  });
}

/** Fig. 14: bench successes (dots) and failures (crosses) over the simulated boundary. */
export function benchPlot(o: {
  outcomes: CheckedOutcome[];
  /** Every pose of the upload (the panels of one verification share their window); default `outcomes`. */
  all?: { x: number; y: number }[];
  /** The region's lattice: the window takes it in. */
  grid?: GridResult | null;
  boundary: Point[][];
  ra?: Point[] | null;
  width: number;
  title?: string;
}): (SVGSVGElement | HTMLElement) & Plot.Plot {
  const k = L();
  const rows = o.outcomes.map((c) => ({
    x: c.x * k,
    y: c.y * k,
    bench: c.success ? 'success' : 'failure',
    simulated: c.simulated,
    agrees: c.agrees === null ? 'excluded' : c.agrees ? 'agrees' : 'disagrees',
    fingertip: c.fingertip,
  }));
  // The window: the lattice (half a step beyond its outer points), R_a and every pose, padded so that no
  // mark is cut at an edge.
  const xs: number[] = [];
  const ys: number[] = [];
  for (const p of o.all ?? o.outcomes) {
    xs.push(p.x * k);
    ys.push(p.y * k);
  }
  if (o.grid) {
    const h = o.grid.step / 2;
    xs.push((o.grid.x0 - h) * k, (o.grid.x0 + (o.grid.nx - 1) * o.grid.step + h) * k);
    ys.push((o.grid.y0 - h) * k, (o.grid.y0 + (o.grid.ny - 1) * o.grid.step + h) * k);
  }
  for (const [x, y] of o.ra ?? []) {
    xs.push(x * k);
    ys.push(y * k);
  }
  const span = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys)) || 1;
  const pad = 0.05 * span;
  const domain = (v: number[]) => (v.length ? [Math.min(...v) - pad, Math.max(...v) + pad] : undefined);
  return Plot.plot({
    width: o.width,
    aspectRatio: 1,
    title: o.title,
    marginLeft: 52,
    marginBottom: 44,
    marginTop: 24,
    marginRight: 24,
    style: { fontSize: '12px' },
    x: { label: ul('x', 'length'), domain: domain(xs), grid: true },
    y: { label: ul('y', 'length'), domain: domain(ys), grid: true },
    symbol: { domain: ['success', 'failure'], range: ['circle', 'times'], legend: true },
    color: {
      domain: ['agrees', 'disagrees', 'excluded'],
      range: ['#2e7d32', '#c62828', '#9e9e9e'],
      legend: true,
    },
    marks: [
      Plot.line(polylines(o.boundary, 'b'), { x: 'x', y: 'y', z: 'z', stroke: 'black', strokeWidth: 1.5 }),
      raMark(o.ra),
      Plot.dot(rows, {
        x: 'x',
        y: 'y',
        symbol: 'bench',
        stroke: 'agrees',
        fill: 'agrees',
        r: 4,
        channels: { simulated: 'simulated', fingertip: 'fingertip' },
        tip: true,
      }),
    ],
  });
}

/** The data coordinates (in the plot's units) under a mouse event, or null outside the scales. */
export function dataPoint(plot: Element & Plot.Plot, ev: MouseEvent): { x: number; y: number } | null {
  // A figure with a legend holds swatch svgs too: the plot's own svg is the figure's child.
  const svg =
    plot.tagName.toLowerCase() === 'svg'
      ? (plot as unknown as SVGSVGElement)
      : plot.querySelector<SVGSVGElement>(':scope > svg');
  if (!svg) return null;
  const rect = svg.getBoundingClientRect();
  if (!rect.width || !rect.height) return null;
  const px = ((ev.clientX - rect.left) * svg.width.baseVal.value) / rect.width;
  const py = ((ev.clientY - rect.top) * svg.height.baseVal.value) / rect.height;
  const xs = plot.scale('x');
  const ys = plot.scale('y');
  if (!xs?.invert || !ys?.invert) return null;
  const x = Number(xs.invert(px));
  const y = Number(ys.invert(py));
  return Number.isFinite(x) && Number.isFinite(y) ? { x, y } : null;
}

/** The lattice point of a region nearest to (x, y) in plot units, or null off the lattice. */
export function nearestCell(result: RegionResult, layer: number, xmm: number, ymm: number): Cell | null {
  const { x0, y0, step, nx, ny } = result.grid;
  const i = Math.round((xmm / L() - x0) / step);
  const k = Math.round((ymm / L() - y0) / step);
  if (i < 0 || i >= nx || k < 0 || k >= ny) return null;
  const rows = result.layers ? result.layers[layer] ?? [] : result.rows ?? [];
  const letter = rows[k]?.[i] ?? '?';
  const xm = x0 + i * step;
  const ym = y0 + k * step;
  return { x: xm * L(), y: ym * L(), xm, ym, letter, outcome: outcomeName(letter) };
}

/** The standard normal quantile (Acklam's rational approximation, relative error below 1.2e-9). */
function normalQuantile(p: number): number {
  const a = [-39.69683028665376, 220.9460984245205, -275.928510446969, 138.357751867269, -30.66479806614716, 2.506628277459239];
  const b = [-54.47609879822406, 161.5858368580409, -155.6989798598866, 66.80131188771972, -13.28068155288572];
  const c = [-0.007784894002430293, -0.3223964580411365, -2.400758277161838, -2.549732539343734, 4.374664141464968, 2.938163982698783];
  const d = [0.007784695709041462, 0.3224671290700398, 2.445134137142996, 3.754408661907416];
  const lo = 0.02425;
  if (p < lo) {
    const q = Math.sqrt(-2 * Math.log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - lo) return -normalQuantile(1 - p);
  const q = p - 0.5;
  const r = q * q;
  return ((((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q) / (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

/** chi²₁(level): the profile-likelihood threshold of a confidence set at `level`. */
export function chiSquared1(level: number): number {
  const z = normalQuantile((1 + level) / 2);
  return z * z;
}

/** The deviance 2 (L_max − L) of each evaluated mu_c. */
export function devianceRows(result: CalibrationResult) {
  const lmax = Math.max(...result.profile.map((p) => p.log_likelihood));
  return result.profile.map((p) => ({
    mu: p.finger_friction,
    deviance: Math.max(0, 2 * (lmax - p.log_likelihood)),
    mismatches: p.mismatches,
    compared: p.compared,
    noise: p.label_noise,
    set: p.in_confidence_set ? 'in the confidence set' : 'outside',
  }));
}

export const CALIBRATION_COLORS = {
  profile: '#1565c0',
  threshold: '#c62828',
  set: '#66bb6a',
  estimate: '#f9a825',
  before: '#78909c',
} as const;

/**
 * The profile likelihood of a calibration: the deviance 2 (L_max − L) against mu_c, the chi-squared
 * threshold at the set's level (dashed red), the confidence set shaded green, the estimate (amber ring and
 * rule) and the model before calibration (grey rule). `zoom` clips the deviance axis near the threshold.
 */
export function profilePlot(o: {
  result: CalibrationResult;
  width: number;
  before?: number | null;
  zoom?: boolean;
  /** Narrow the mu_c axis to the confidence set and its surroundings. */
  focus?: boolean;
}): (SVGSVGElement | HTMLElement) & Plot.Plot {
  const r = o.result;
  const rows = devianceRows(r);
  const threshold = chiSquared1(r.confidence.level);
  const est = r.parameters.finger_friction;
  const xs = rows.map((d) => d.mu);
  // A set narrower than a couple of pixels is still drawn: widen its band to 2 px of the x range.
  const span = Math.max(...xs) - Math.min(...xs) || 1;
  const [lo, hi] = r.confidence.finger_friction;
  const pad = Math.max(hi - lo, 0.05 * span);
  const xdomain = o.focus ? [Math.max(Math.min(...xs), lo - pad), Math.min(Math.max(...xs), hi + pad)] : undefined;
  const visible = xdomain ? rows.filter((d) => d.mu >= xdomain[0] && d.mu <= xdomain[1]) : rows;
  const xspan = xdomain ? xdomain[1] - xdomain[0] : span;
  const top = Math.max(...visible.map((d) => d.deviance), threshold);
  const ymax = o.zoom ? Math.min(top, threshold * 4) : top;
  const minWidth = (3 * xspan) / Math.max(200, o.width);
  const bands = r.confidence.sets.finger_friction.map(([a, b]) => {
    const m = (a + b) / 2;
    const w = Math.max(b - a, minWidth) / 2;
    return { a: m - w, b: m + w };
  });
  const C = CALIBRATION_COLORS;
  return Plot.plot({
    width: o.width,
    height: Math.max(240, Math.min(360, o.width * 0.55)),
    marginLeft: 56,
    marginRight: 20,
    marginBottom: 40,
    x: { label: `fingertip friction μ_c${xdomain ? ' (around the set)' : ''}`, grid: true, domain: xdomain },
    y: { label: `deviance 2 (L_max − L)${o.zoom && top > ymax ? ' (clipped)' : ''}`, grid: true, domain: [0, ymax * 1.05], clamp: false },
    clip: true,
    marks: [
      Plot.rect(bands, {
        x1: 'a',
        x2: 'b',
        fill: C.set,
        fillOpacity: 0.3,
        stroke: C.set,
        strokeOpacity: 0.8,
        className: 'confidence-set',
        ariaDescription: 'confidence set',
      }),
      Plot.ruleY([threshold], { stroke: C.threshold, strokeWidth: 1.5, strokeDasharray: '6,4', className: 'threshold' }),
      Plot.text([threshold], {
        y: (t: number) => t,
        frameAnchor: 'right',
        dy: -7,
        dx: -4,
        text: () => `χ²₁(${r.confidence.level}) = ${threshold.toFixed(2)}`,
        fill: C.threshold,
        fontSize: 11,
        textAnchor: 'end',
      }),
      o.before !== null && o.before !== undefined
        ? Plot.ruleX([o.before], { stroke: C.before, strokeWidth: 1.5, strokeDasharray: '2,3', className: 'before' })
        : null,
      Plot.ruleX([est], { stroke: C.estimate, strokeWidth: 2, className: 'estimate' }),
      Plot.line(rows, { x: 'mu', y: 'deviance', stroke: C.profile, strokeWidth: 1.8, className: 'profile' }),
      Plot.dot(rows, {
        x: 'mu',
        y: 'deviance',
        r: 2.5,
        fill: (d: { set: string }) => (d.set === 'outside' ? C.profile : '#2e7d32'),
        channels: { mismatches: 'mismatches', compared: 'compared', 'label noise': 'noise' },
        className: 'profile-points',
        tip: true,
      }),
      Plot.dot([est], { x: (m: number) => m, y: () => 0, r: 6, stroke: C.estimate, strokeWidth: 2.5, fill: 'white', className: 'estimate-mark' }),
    ],
  });
}
