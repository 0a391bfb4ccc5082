// The unit choice of the dashboard: lengths in m or mm, angles in rad or deg (rates per second), kept in
// localStorage. The API always takes and answers SI (m, rad, s): values are converted at the edge, when
// shown and when a typed value is sent, and every number shown or typed carries its unit.

import { useEffect, useState } from 'preact/hooks';

export type LengthUnit = 'm' | 'mm';
export type AngleUnit = 'rad' | 'deg';

export interface Units {
  length: LengthUnit;
  angle: AngleUnit;
}

/** What a number measures. */
export type Quantity = 'length' | 'speed' | 'angle' | 'angular-speed' | 'area' | 'volume' | 'time' | 'none';

const KEY = 'grasplab.units';
/** The paper's units: its figures are drawn in mm, its rates in deg/s. */
export const DEFAULT_UNITS: Units = { length: 'mm', angle: 'deg' };

function load(): Units {
  try {
    const raw = JSON.parse(localStorage.getItem(KEY) ?? 'null') as Partial<Units> | null;
    return {
      length: raw?.length === 'm' || raw?.length === 'mm' ? raw.length : DEFAULT_UNITS.length,
      angle: raw?.angle === 'rad' || raw?.angle === 'deg' ? raw.angle : DEFAULT_UNITS.angle,
    };
  } catch {
    return { ...DEFAULT_UNITS };
  }
}

let current: Units = load();
const listeners = new Set<() => void>();

export function getUnits(): Units {
  return current;
}

export function setUnits(u: Partial<Units>): void {
  current = { ...current, ...u };
  try {
    localStorage.setItem(KEY, JSON.stringify(current));
  } catch {
    // Storage disabled: the choice lasts for this page.
  }
  listeners.forEach((l) => l());
}

export function onUnitsChange(l: () => void): () => void {
  listeners.add(l);
  return () => listeners.delete(l);
}

/** The current units; the component re-renders when they change. */
export function useUnits(): Units {
  const [u, setU] = useState(current);
  useEffect(() => {
    setU(current);
    return onUnitsChange(() => setU(current));
  }, []);
  return u;
}

/** Displayed units per SI unit. */
export function factor(q: Quantity, u: Units = current): number {
  const l = u.length === 'mm' ? 1000 : 1;
  const a = u.angle === 'deg' ? 180 / Math.PI : 1;
  switch (q) {
    case 'length':
    case 'speed':
      return l;
    case 'angle':
    case 'angular-speed':
      return a;
    case 'area':
      return l * l;
    case 'volume':
      return l * l * a;
    default:
      return 1;
  }
}

/** The unit's symbol ('' for a plain number). */
export function unitOf(q: Quantity, u: Units = current): string {
  switch (q) {
    case 'length':
      return u.length;
    case 'speed':
      return `${u.length}/s`;
    case 'angle':
      return u.angle;
    case 'angular-speed':
      return `${u.angle}/s`;
    case 'area':
      return `${u.length}²`;
    case 'volume':
      return `${u.length}²·${u.angle}`;
    case 'time':
      return 's';
    default:
      return '';
  }
}

/** A label with its unit in brackets: `label('l0', 'length')` → `l0 [mm]`. */
export function label(text: string, q: Quantity, u: Units = current): string {
  const s = unitOf(q, u);
  return s ? `${text} [${s}]` : text;
}

/** An SI value in the chosen unit, as a number. */
export function toShown(q: Quantity, si: number, u: Units = current): number {
  return si * factor(q, u);
}

/** A number typed in the chosen unit, in SI. Degrees convert by π/180 (so 45 deg is Math.PI / 4). */
export function toSI(q: Quantity, shown: number, u: Units = current): number {
  if ((q === 'angle' || q === 'angular-speed') && u.angle === 'deg') return (shown * Math.PI) / 180;
  const f = factor(q, u);
  return f === 1 ? shown : shown / f;
}

/** A number without float noise, for an input's text (0.1 + 0.2 → 0.3). */
export function clean(v: number): string {
  if (!Number.isFinite(v)) return String(v);
  return String(+v.toPrecision(12));
}

/** An SI value as the text of an input in the chosen unit. */
export function inputText(q: Quantity, si: number | null | undefined, u: Units = current): string {
  return si === null || si === undefined ? '' : clean(toShown(q, si, u));
}

/** Compact numbers (`fmt(0.000434)` → `4.34e-4`). */
export function fmt(v: number | null | undefined, digits = 4): string {
  if (v === null || v === undefined || Number.isNaN(v)) return '—';
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e-3 && a < 1e5) return String(+v.toPrecision(digits));
  return v.toExponential(digits - 1).replace(/\.?0+e/, 'e');
}

/** An SI value shown in the chosen unit with its symbol: `show('length', 0.01)` → `10 mm`. */
export function show(q: Quantity, si: number | null | undefined, u: Units = current, digits = 4): string {
  if (si === null || si === undefined || Number.isNaN(si)) return '—';
  const s = unitOf(q, u);
  return s ? `${fmt(toShown(q, si, u), digits)} ${s}` : fmt(si, digits);
}

/** The quantity of each searchable strategy parameter (docs/formats/scenario.md). */
export const PARAM_QUANTITY: Record<string, Quantity> = {
  l0: 'length',
  l_final: 'length',
  l_dot: 'speed',
  theta_dot: 'angular-speed',
  speed_scale: 'none',
  approach: 'time',
};

export const paramQuantity = (name: string): Quantity => PARAM_QUANTITY[name] ?? 'none';

/** A strategy's parameters, each in the chosen unit: `l_dot = -3 mm/s, theta_dot = 90 deg/s`. */
export function paramsText(p: Record<string, number> | null | undefined, u: Units = current): string {
  if (!p) return '—';
  return Object.entries(p)
    .map(([k, v]) => `${k} = ${show(paramQuantity(k), v, u)}`)
    .join(', ');
}

/**
 * Text holding numbers (one value, a "min, max" pair, or rows like "x, y, w"), typed in some units, as
 * typed in others: the n-th number of each line is of `columns[n % columns.length]`.
 */
export function convertText(text: string, columns: Quantity[], from: Units, to: Units): string {
  if (columns.every((q) => factor(q, from) === factor(q, to))) return text;
  return text
    .split('\n')
    .map((line) => {
      let n = 0;
      return line.replace(/-?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?/g, (m) => {
        const q = columns[n++ % columns.length];
        const v = Number(m);
        return Number.isFinite(v) ? clean(toShown(q, toSI(q, v, from), to)) : m;
      });
    })
    .join('\n');
}

/**
 * The state of an input that takes numbers in the chosen units: the text is kept with the units it was
 * typed in and shown converted when the choice changes; `si(text)` reads a value typed now.
 */
export function useUnitText(columns: Quantity[], initial: string | (() => string)) {
  const u = useUnits();
  const [state, setState] = useState(() => ({ text: typeof initial === 'function' ? initial() : initial, units: u }));
  const text = convertText(state.text, columns, state.units, u);
  const set = (t: string) => setState({ text: t, units: getUnits() });
  return [text, set] as const;
}

/** Like useUnitText for one value, with its initial value in SI (null: blank). */
export function useQuantity(q: Quantity, initialSI: number | null) {
  return useUnitText([q], () => inputText(q, initialSI));
}

/** A value typed in the chosen unit, in SI (NaN when blank or not a number: the server names the field). */
export function siOf(q: Quantity, text: string, u: Units = current): number {
  const t = text.trim();
  const v = t === '' ? NaN : Number(t);
  return Number.isFinite(v) ? toSI(q, v, u) : v;
}
