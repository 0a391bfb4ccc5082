// A bench file read in the browser before it is uploaded: the rows, the poses off the region's lattice
// (simulated on their own), repeated poses and poses outside the region's window, and the server's answer
// foretold. The checks mirror the service's, in the order it makes them: parse_outcomes_csv and
// validate_outcomes (src/spec/bench.rs), check_window and the 2-D orientation check
// (src/http/verifications.rs), lattice_point (src/bench.rs, crates/search/src/agreement.rs).

import type { FieldError, RegionResult } from './types';

/** Poses within this (m, rad) are one pose (grasplab_search::agreement::SAME_POSE). */
const SAME_POSE = 1e-9;
const MAX_OUTCOMES = 100_000;
const MAX_FINGERTIP = 100;
const MAX_NOTES = 2000;
/** The service lists at most this many problems of one kind. */
const MAX_REPORTED = 100;
const SUCCESS_WORDS = ['true', '1', 'yes', 'y', 'success', 'grasped', 'o'];
const FAILURE_WORDS = ['false', '0', 'no', 'n', 'failure', 'failed', 'x'];
const COLUMNS = ['x', 'y', 'theta', 'success', 'fingertip', 'notes'];

export interface BenchRow {
  x: number;
  y: number;
  theta?: number;
  success: boolean;
  fingertip?: string;
  notes?: string;
}

export interface Preview {
  /** Data rows (outcomes) read. */
  rows: number;
  successes: number;
  failures: number;
  /** Poses on the region's lattice (judged by its cells) and off it (simulated on their own). */
  onLattice: number;
  offLattice: number;
  /** Outcomes that repeat an earlier pose: [index, the earlier index]. */
  duplicates: [number, number][];
  /** Poses outside the region's window (half a step of slack). */
  outside: number;
  /** Fingertip labels with their counts. */
  fingertips: Record<string, number>;
  /** What the service will refuse, as it would say it (empty: it will accept the upload). */
  errors: FieldError[];
  /** The outcomes as read (null when the file could not be read). */
  outcomes: BenchRow[] | null;
}

/** Rust's f64::round: halves away from zero. */
const round = (v: number) => Math.sign(v) * Math.round(Math.abs(v));

/** A number as Rust's f64::from_str reads it (so "inf" and "NaN" parse; "" and "1,5" do not). */
function parseNumber(s: string): number | null {
  if (/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(s)) return Number(s);
  const w = s.toLowerCase().replace(/^[+]/, '');
  if (w === 'inf' || w === 'infinity') return Infinity;
  if (w === '-inf' || w === '-infinity') return -Infinity;
  if (w === 'nan' || w === '-nan') return NaN;
  return null;
}

/** CSV records (quotes as RFC 4180), each field trimmed; blank lines skipped. */
function csvRecords(text: string): string[][] {
  const out: string[][] = [];
  let rec: string[] = [];
  let field = '';
  let quoted = false;
  let any = false;
  const endField = () => {
    rec.push(field.trim());
    field = '';
  };
  const endRecord = () => {
    endField();
    if (any || rec.length > 1 || rec[0] !== '') out.push(rec);
    rec = [];
    any = false;
  };
  for (let i = 0; i < text.length; i++) {
    const c = text[i];
    if (quoted) {
      if (c === '"' && text[i + 1] === '"') {
        field += '"';
        i++;
      } else if (c === '"') quoted = false;
      else field += c;
    } else if (c === '"') {
      quoted = true;
      any = true;
    } else if (c === ',') {
      endField();
      any = true;
    } else if (c === '\n' || c === '\r') {
      if (c === '\r' && text[i + 1] === '\n') i++;
      endRecord();
    } else field += c;
  }
  if (field !== '' || rec.length || any) endRecord();
  return out;
}

class Refused extends Error {
  errors: FieldError[];
  constructor(errors: FieldError[]) {
    super(errors.map((e) => `${e.pointer}: ${e.message}`).join('; '));
    this.errors = errors;
  }
}

const refuse = (pointer: string, message: string): never => {
  throw new Refused([{ pointer, message }]);
};

/** A CSV upload's rows, as parse_outcomes_csv reads them. */
function parseCsv(text: string): BenchRow[] {
  const records = csvRecords(text);
  if (!records.length) refuse('', 'unreadable CSV header: the file is empty');
  const headers = records[0];
  headers.forEach((h, i) => {
    if (headers.slice(0, i).some((g) => g.toLowerCase() === h.toLowerCase())) refuse('', `the CSV column "${h}" appears more than once`);
    if (!COLUMNS.includes(h.toLowerCase())) {
      refuse('', `unknown CSV column "${h}"; expected x, y, success and optionally theta, fingertip, notes`);
    }
  });
  const col = (n: string) => headers.findIndex((h) => h.toLowerCase() === n);
  const [cx, cy, cs, ct, cf, cn] = ['x', 'y', 'success', 'theta', 'fingertip', 'notes'].map(col);
  if (cx < 0 || cy < 0 || cs < 0) refuse('', 'the CSV header must name the columns x, y and success');
  return records.slice(1).map((r, k) => {
    const p = `/outcomes/${k}`;
    if (r.length !== headers.length) refuse(p, `unreadable CSV row: found ${r.length} fields, the header has ${headers.length}`);
    if (k >= MAX_OUTCOMES) refuse('/outcomes', `must hold at most ${MAX_OUTCOMES} outcomes`);
    const number = (c: number, name: string) => {
      const v = parseNumber(r[c]);
      return v === null ? refuse(`${p}/${name}`, `"${r[c]}" is not a number`) : v;
    };
    const s = r[cs].toLowerCase();
    const success = SUCCESS_WORDS.includes(s) ? true : FAILURE_WORDS.includes(s) ? false : null;
    if (success === null) refuse(`${p}/success`, `"${s}" is neither a success (true, 1, yes) nor a failure (false, 0, no)`);
    const x = number(cx, 'x');
    const y = number(cy, 'y');
    const row: BenchRow = { x, y, success: success! };
    if (ct >= 0 && r[ct] !== '') row.theta = number(ct, 'theta');
    if (cf >= 0 && r[cf] !== '') row.fingertip = r[cf];
    if (cn >= 0 && r[cn] !== '') row.notes = r[cn];
    return row;
  });
}

/** A JSON upload's outcomes: a list, or an object with `outcomes`. */
function parseJson(text: string): BenchRow[] {
  let doc: unknown;
  try {
    doc = JSON.parse(text);
  } catch (e) {
    return refuse('', `the file is not JSON: ${(e as Error).message}`);
  }
  const list = Array.isArray(doc) ? doc : (doc as { outcomes?: unknown } | null)?.outcomes;
  if (!Array.isArray(list)) return refuse('', 'a JSON file holds a list of outcomes, or {"outcomes": [...]}');
  const errors: FieldError[] = [];
  const rows = list.map((o, k) => {
    const p = `/outcomes/${k}`;
    if (!o || typeof o !== 'object' || Array.isArray(o)) {
      errors.push({ pointer: p, message: 'must be an object {"x", "y", "success", ...}' });
      return { x: NaN, y: NaN, success: false };
    }
    const d = o as Record<string, unknown>;
    for (const key of Object.keys(d)) {
      if (!COLUMNS.includes(key)) errors.push({ pointer: `${p}/${key}`, message: `unknown field \`${key}\`, expected one of ${COLUMNS.map((c) => `\`${c}\``).join(', ')}` });
    }
    for (const key of ['x', 'y']) if (typeof d[key] !== 'number') errors.push({ pointer: `${p}/${key}`, message: 'must be a number' });
    if (d.theta !== undefined && d.theta !== null && typeof d.theta !== 'number') errors.push({ pointer: `${p}/theta`, message: 'must be a number' });
    if (typeof d.success !== 'boolean') errors.push({ pointer: `${p}/success`, message: 'must be true or false' });
    for (const key of ['fingertip', 'notes']) {
      if (d[key] !== undefined && d[key] !== null && typeof d[key] !== 'string') errors.push({ pointer: `${p}/${key}`, message: 'must be a string' });
    }
    return {
      x: d.x as number,
      y: d.y as number,
      ...(typeof d.theta === 'number' ? { theta: d.theta } : {}),
      success: d.success === true,
      ...(typeof d.fingertip === 'string' ? { fingertip: d.fingertip } : {}),
      ...(typeof d.notes === 'string' ? { notes: d.notes } : {}),
    };
  });
  if (errors.length) throw new Refused(errors.slice(0, MAX_REPORTED));
  return rows;
}

/** validate_outcomes: finite numbers, short labels, each pose once. */
function validate(rows: BenchRow[]): FieldError[] {
  const errors: FieldError[] = [];
  if (!rows.length) errors.push({ pointer: '/outcomes', message: 'must hold at least one outcome' });
  if (rows.length > MAX_OUTCOMES) errors.push({ pointer: '/outcomes', message: `must hold at most ${MAX_OUTCOMES} outcomes` });
  rows.forEach((r, k) => {
    const p = `/outcomes/${k}`;
    for (const [name, v] of [['x', r.x], ['y', r.y], ['theta', r.theta]] as const) {
      if (v !== undefined && !Number.isFinite(v)) errors.push({ pointer: `${p}/${name}`, message: 'must be a finite number' });
    }
    if (r.fingertip && [...r.fingertip].length > MAX_FINGERTIP) errors.push({ pointer: `${p}/fingertip`, message: `must be at most ${MAX_FINGERTIP} characters` });
    if (r.notes && [...r.notes].length > MAX_NOTES) errors.push({ pointer: `${p}/notes`, message: `must be at most ${MAX_NOTES} characters` });
  });
  return errors.slice(0, MAX_REPORTED + 1);
}

/** repeated_poses: each outcome repeating an earlier pose (within 1e-9), with the earlier one. */
export function repeatedPoses(rows: BenchRow[]): [number, number][] {
  const first = new Map<string, number>();
  const out: [number, number][] = [];
  rows.forEach((r, k) => {
    const key = [r.x, r.y, r.theta ?? 0].map((v) => round(v / SAME_POSE)).join(',');
    const j = first.get(key);
    if (j === undefined) first.set(key, k);
    else out.push([k, j]);
  });
  return out;
}

/** lattice_index: the whole number a with a·step = value (within 1e-9), if any. */
function latticeIndex(value: number, step: number): number | null {
  const a = round(value / step);
  return Math.abs(a * step - value) <= SAME_POSE && Math.abs(a) < 1e15 ? a : null;
}

/** The region's lattice: per axis the first index, the count and the step. */
function axes(r: RegionResult) {
  const { x0, y0, step, nx, ny } = r.grid;
  const layers = r.layers?.length ?? r.ntheta ?? 0;
  const ts = r.theta_step ?? 0;
  return {
    x: { first: round(x0 / step), count: nx, step },
    y: { first: round(y0 / step), count: ny, step },
    theta: r.layers || r.ntheta ? { first: round((r.theta0 ?? 0) / ts), count: layers, step: ts } : null,
  };
}

function onLattice(r: BenchRow, region: RegionResult): boolean {
  const a = axes(region);
  const inAxis = (v: number, ax: { first: number; count: number; step: number }) => {
    const i = latticeIndex(v, ax.step);
    return i !== null && i - ax.first >= 0 && i - ax.first < ax.count;
  };
  const theta = r.theta ?? 0;
  const t = a.theta ? inAxis(theta, a.theta) : Math.abs(theta) <= SAME_POSE;
  return inAxis(r.x, a.x) && inAxis(r.y, a.y) && t;
}

/** check_window: each pose within the lattice box widened by half a step. */
function windowErrors(rows: BenchRow[], region: RegionResult): FieldError[] {
  const a = axes(region);
  const box = (ax: { first: number; count: number; step: number }) => [ax.first * ax.step, (ax.first + ax.count - 1) * ax.step, ax.step / 2];
  const checks: [string, number[]][] = [
    ['x', box(a.x)],
    ['y', box(a.y)],
  ];
  if (a.theta) checks.push(['theta', box(a.theta)]);
  const errors: FieldError[] = [];
  rows.forEach((r, k) => {
    for (const [name, [lo, hi, slack]] of checks) {
      const v = name === 'x' ? r.x : name === 'y' ? r.y : (r.theta ?? 0);
      if (v >= lo - slack && v <= hi + slack) continue;
      const unit = name === 'theta' ? 'rad' : 'm';
      let message = `${v} ${unit} is outside the region's window [${lo}, ${hi}] ${unit}`;
      const scaled = v * 1e-3;
      if (name !== 'theta' && scaled >= lo - slack && scaled <= hi + slack) {
        message += `; it looks like millimetres: the API takes metres (${v} mm is ${scaled} m)`;
      }
      errors.push({ pointer: `/outcomes/${k}/${name}`, message });
    }
  });
  return errors;
}

/** Reads a bench file (CSV, or JSON when `json`) against a completed region's result. */
export function previewBench(text: string, json: boolean, region: RegionResult | null): Preview {
  const empty: Preview = {
    rows: 0,
    successes: 0,
    failures: 0,
    onLattice: 0,
    offLattice: 0,
    duplicates: [],
    outside: 0,
    fingertips: {},
    errors: [],
    outcomes: null,
  };
  let rows: BenchRow[];
  try {
    rows = json ? parseJson(text) : parseCsv(text);
  } catch (e) {
    if (e instanceof Refused) return { ...empty, errors: e.errors };
    throw e;
  }
  const duplicates = repeatedPoses(rows);
  const on = region ? rows.filter((r) => onLattice(r, region)).length : 0;
  const outside = region ? windowErrors(rows, region) : [];
  const fingertips: Record<string, number> = {};
  for (const r of rows) {
    const t = (r.fingertip ?? '').trim();
    if (t) fingertips[t] = (fingertips[t] ?? 0) + 1;
  }
  // The service stops at the first stage that fails.
  let errors = validate(rows);
  if (!errors.length) errors = duplicates.slice(0, MAX_REPORTED).map(([k, j]) => ({ pointer: `/outcomes/${k}`, message: `repeats the pose of /outcomes/${j}: give one outcome per initial pose` }));
  if (!errors.length) errors = outside.slice(0, MAX_REPORTED + 1);
  if (!errors.length && region && !region.layers) {
    const k = rows.findIndex((r) => (r.theta ?? 0) !== 0);
    if (k >= 0) errors = [{ pointer: `/outcomes/${k}/theta`, message: 'the region is 2-D: orientations must be 0' }];
  }
  return {
    rows: rows.length,
    successes: rows.filter((r) => r.success).length,
    failures: rows.filter((r) => !r.success).length,
    onLattice: on,
    offLattice: region ? rows.length - on : 0,
    duplicates,
    outside: new Set(outside.map((e) => e.pointer.split('/')[2])).size,
    fingertips,
    errors,
    outcomes: rows,
  };
}
