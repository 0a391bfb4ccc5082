// Labelled form controls that show the server's field errors beside the field they name: each control
// carries the JSON pointer of its value in the request body, and reads the errors of the last answer.

import { createContext, type ComponentChildren } from 'preact';
import { useContext, useState } from 'preact/hooks';
import { ApiError, messageOf, post } from '../api';
import type { FieldError } from '../types';
import { type Quantity, toSI, unitOf, useUnitText, useUnits } from '../units';

interface FormState {
  error: ApiError | null;
  /** Pointers some field claims, so the form can list the unclaimed ones. */
  claimed: Set<string>;
}

const FormCtx = createContext<FormState>({ error: null, claimed: new Set() });

let idCounter = 0;
export function useId(prefix: string): string {
  const [id] = useState(() => `${prefix}-${++idCounter}`);
  return id;
}

/** Errors at exactly `pointer` (or below it when `deep`). */
function errorsAt(error: ApiError | null, pointers: string[], deep: boolean): FieldError[] {
  if (!error) return [];
  return error.errors.filter((e) =>
    pointers.some((p) => e.pointer === p || (deep && e.pointer.startsWith(p + '/'))),
  );
}

export interface FieldProps {
  label: ComponentChildren;
  /** JSON pointer(s) of the value in the request body. */
  pointer?: string | string[];
  /** Also claim errors below the pointer (a list typed as text). */
  deep?: boolean;
  hint?: ComponentChildren;
  children: (aria: {
    id: string;
    'aria-invalid'?: 'true';
    'aria-describedby'?: string;
  }) => ComponentChildren;
  class?: string;
}

export function Field({ label, pointer, deep, hint, children, class: cls }: FieldProps) {
  const { error, claimed } = useContext(FormCtx);
  const id = useId('f');
  const pointers = pointer === undefined ? [] : Array.isArray(pointer) ? pointer : [pointer];
  pointers.forEach((p) => claimed.add(deep ? p + '/*' : p));
  const errs = errorsAt(error, pointers, !!deep);
  const described = [hint ? `${id}-hint` : '', errs.length ? `${id}-error` : ''].filter(Boolean).join(' ');
  return (
    <div class={`field ${errs.length ? 'has-error' : ''} ${cls ?? ''}`} data-pointer={pointers.join(' ')}>
      <label for={id}>{label}</label>
      {children({
        id,
        ...(errs.length ? { 'aria-invalid': 'true' as const } : {}),
        ...(described ? { 'aria-describedby': described } : {}),
      })}
      {hint && (
        <small id={`${id}-hint`} class="hint">
          {hint}
        </small>
      )}
      {errs.length > 0 && (
        <p id={`${id}-error`} class="field-error" role="alert">
          {errs.map((e) => (
            <span key={e.pointer + e.message}>
              {e.message}
              {errs.length > 1 || deep ? ` (${e.pointer})` : ''}
            </span>
          ))}
        </p>
      )}
    </div>
  );
}

/** A Field of one text input, kept as typed: `onInput` gets the text of each edit. */
export function TextField({
  value,
  onInput,
  inputMode,
  placeholder,
  ...field
}: Omit<FieldProps, 'children'> & {
  value: string;
  onInput: (text: string) => void;
  /** The keyboard a touch screen offers (numbers stay text until the request is built). */
  inputMode?: 'decimal' | 'numeric';
  placeholder?: string;
}) {
  return (
    <Field {...field}>
      {(a) => (
        <input
          {...a}
          inputMode={inputMode}
          placeholder={placeholder}
          value={value}
          onInput={(e) => onInput(e.currentTarget.value)}
        />
      )}
    </Field>
  );
}

/** A Field choosing one of fixed `options` (value → what the option reads), in their order. */
export function SelectField<V extends string>({
  value,
  onChange,
  options,
  ...field
}: Omit<FieldProps, 'children'> & { value: V; onChange: (value: V) => void; options: Record<V, string> }) {
  return (
    <Field {...field}>
      {(a) => (
        <select {...a} value={value} onChange={(e) => onChange(e.currentTarget.value as V)}>
          {(Object.entries(options) as [V, string][]).map(([v, label]) => (
            <option key={v} value={v}>
              {label}
            </option>
          ))}
        </select>
      )}
    </Field>
  );
}

function claims(claimed: Set<string>, pointer: string): boolean {
  if (claimed.has(pointer)) return true;
  for (const c of claimed) {
    if (c.endsWith('/*') && (pointer === c.slice(0, -2) || pointer.startsWith(c.slice(0, -1)))) return true;
  }
  return false;
}

export interface FormProps {
  /** Builds and sends the request; a thrown ApiError is shown beside the fields. */
  onSubmit: () => Promise<unknown>;
  submitLabel: string;
  children: ComponentChildren;
  label: string;
  /** Shown after a successful submit. */
  success?: ComponentChildren;
  class?: string;
}

export function Form({ onSubmit, submitLabel, children, label, success, class: cls }: FormProps) {
  const [error, setError] = useState<ApiError | null>(null);
  const [other, setOther] = useState<string | null>(null);
  const [busy, setBusy] = useState(false);
  const [done, setDone] = useState(false);
  const submit = async (ev: Event) => {
    ev.preventDefault();
    setBusy(true);
    setDone(false);
    try {
      await onSubmit();
      setError(null);
      setOther(null);
      setDone(true);
    } catch (e) {
      if (e instanceof ApiError) {
        setError(e);
        setOther(null);
      } else {
        setError(null);
        setOther(messageOf(e));
      }
    } finally {
      setBusy(false);
    }
  };
  return (
    <FormCtx.Provider value={{ error, claimed: new Set<string>() }}>
      <form class={`form ${cls ?? ''}`} onSubmit={submit} aria-label={label} noValidate>
        {children}
        <div class="form-actions">
          <button type="submit" disabled={busy}>
            {busy ? 'Sending…' : submitLabel}
          </button>
          {done && success && !error && (
            <span class="form-success" role="status">
              {success}
            </span>
          )}
        </div>
        <FormErrors other={other} />
      </form>
    </FormCtx.Provider>
  );
}

/** A Form's props but its submit: where the document goes, the heading, how it is built and who gets the answer. */
export type NamedFormProps<A> = Omit<FormProps, 'onSubmit'> & {
  path: string;
  heading: string;
  build: () => Record<string, unknown>;
  onSent: (answer: A) => void;
};

/**
 * A form sending a named document to `path`: the name field, then `children`; `build` makes the rest of the
 * document from what is typed (throwing a labelled Error for text that does not parse), and `onSent` gets
 * the answer.
 */
export function NamedForm<A>({ path, heading, build, onSent, children, ...form }: NamedFormProps<A>) {
  const [name, setName] = useState('');
  const submit = async () => {
    onSent(await post<A>(path, { name: name || undefined, ...build() }));
  };
  return (
    <Form {...form} onSubmit={submit}>
      <h3>{heading}</h3>
      <TextField label="Name" pointer="/name" value={name} onInput={setName} />
      {children}
    </Form>
  );
}

/** The answer's problem, with the field errors no field of the form claimed (rendered after the fields). */
function FormErrors({ other }: { other: string | null }) {
  const { error, claimed } = useContext(FormCtx);
  if (!error && !other) return null;
  const unclaimed = error ? error.errors.filter((e) => !claims(claimed, e.pointer)) : [];
  return (
    <div class="form-error" role="alert">
      <strong>{error ? `${error.title} (${error.status})` : 'Error'}</strong>
      {error && error.errors.length === 0 && <p>{messageOf(error)}</p>}
      {other && <p>{other}</p>}
      {unclaimed.length > 0 && (
        <ul>
          {unclaimed.map((e) => (
            <li key={e.pointer + e.message}>
              <code>{e.pointer || '/'}</code>: {e.message}
            </li>
          ))}
        </ul>
      )}
      {error && error.errors.length > 0 && unclaimed.length === 0 && <p>See the fields marked above.</p>}
    </div>
  );
}

/** A number typed as text: kept as the string typed, parsed only when the request is built. */
export function num(s: string): number {
  const t = s.trim();
  return t === '' ? NaN : Number(t);
}

/**
 * The numbers of text typed as rows (one per line or separated by ;), each row as typed and its numbers;
 * brackets and parentheses are ignored, and whatever is not a number is NaN.
 */
function numberRows(text: string): { row: string; values: number[] }[] {
  return text
    .split(/[\n;]+/)
    .map((s) => s.trim())
    .filter(Boolean)
    .map((row) => ({
      row,
      values: row
        .replace(/[[\]()]/g, '')
        .split(/[,\s]+/)
        .filter(Boolean)
        .map(Number),
    }));
}

/** Whether a row holds `n` finite numbers. */
const holds = (values: number[], n: number) => values.length === n && values.every((v) => Number.isFinite(v));

/** Parses "x, y" pairs (one per line or separated by ;) into points; throws a labelled Error. */
export function parsePoints(text: string): [number, number][] {
  return numberRows(text).map(({ row, values }): [number, number] => {
    if (!holds(values, 2)) throw new Error(`"${row}" is not a vertex "x, y"`);
    return [values[0], values[1]];
  });
}

export function formatPoints(pts: [number, number][]): string {
  return pts.map(([x, y]) => `${+x.toPrecision(6)}, ${+y.toPrecision(6)}`).join('\n');
}

/**
 * Fingertip friction typed as text: blank → undefined (the field is left out: frictionless), one number →
 * mu_c for every finger, numbers separated by commas or spaces → one per finger. Non-numbers become NaN,
 * which the server rejects at the field's pointer.
 */
export function parseFriction(text: string): number | number[] | undefined {
  const parts = text
    .split(/[,;\s]+/)
    .map((s) => s.trim())
    .filter(Boolean);
  if (parts.length === 0) return undefined;
  const values = parts.map((p) => num(p));
  return values.length === 1 ? values[0] : values;
}

export function formatFriction(f: number | number[] | undefined): string {
  if (f === undefined) return '';
  return Array.isArray(f) ? f.join(', ') : String(f);
}

/** Feet typed as "x, y, w" per line, x and y in the chosen length unit (object frame): [x, y, w] with x, y in metres. */
export function parseFeet(text: string): [number, number, number][] {
  return numberRows(text).map(({ row, values }, i): [number, number, number] => {
    if (!holds(values, 3)) throw new Error(`foot ${i + 1} (“${row}”) is not “x, y, w” (x, y in ${unitOf('length')}, w > 0)`);
    return [toSI('length', values[0]), toSI('length', values[1]), values[2]];
  });
}

/** The columns of the feet: x, y in the chosen length unit, a weight. */
const FEET_COLUMNS: Quantity[] = ['length', 'length', 'none'];

/** The state of the support fields, and the `support` document they make (undefined when all are blank). */
export function useSupport() {
  const [mu, setMu] = useState('');
  const [mass, setMass] = useState('');
  const [gravity, setGravity] = useState('');
  const [pressure, setPressure] = useState<'uniform' | 'points'>('uniform');
  const [feet, setFeet] = useUnitText(FEET_COLUMNS, '');
  const build = (): Record<string, unknown> | undefined => {
    const doc: Record<string, unknown> = {};
    if (mu.trim()) doc.mu = num(mu);
    if (mass.trim()) doc.mass = num(mass);
    if (gravity.trim()) doc.gravity = num(gravity);
    if (pressure === 'points') doc.pressure = { kind: 'points', points: parseFeet(feet) };
    return Object.keys(doc).length ? doc : undefined;
  };
  return { mu, setMu, mass, setMass, gravity, setGravity, pressure, setPressure, feet, setFeet, build };
}

/** The floor support of a region or search document: friction, load and where the part stands. */
export function SupportFields({ s }: { s: ReturnType<typeof useSupport> }) {
  const L = unitOf('length', useUnits());
  const placeholder = L === 'mm' ? '5, 0, 1\n-2.5, 4.33, 1\n-2.5, -4.33, 1' : '0.005, 0, 1\n-0.0025, 0.00433, 1\n-0.0025, -0.00433, 1';
  return (
    <fieldset class="support-fields">
      <legend>Floor support (optional)</legend>
      <div class="row three">
        <TextField label="Floor friction μ" pointer="/support/mu" hint="blank: 0.3" inputMode="decimal" value={s.mu} onInput={s.setMu} />
        <TextField label="Mass [kg]" pointer="/support/mass" hint="blank: 0.0195" inputMode="decimal" value={s.mass} onInput={s.setMass} />
        <TextField label="Gravity [m/s²]" pointer="/support/gravity" hint="blank: 9.81" inputMode="decimal" value={s.gravity} onInput={s.setGravity} />
      </div>
      <SelectField
        label="Pressure under the part"
        pointer={['/support/pressure', '/support/pressure/kind']}
        value={s.pressure}
        onChange={s.setPressure}
        options={{ uniform: 'uniform over the footprint', points: 'on feet (support points)' }}
      />
      {s.pressure === 'points' && (
        <Field
          label={`Feet: one “x, y, w” per line, x and y in ${L} (object frame), weight w > 0`}
          pointer="/support/pressure/points"
          deep
          hint="Weights are normalised; the centre of friction is their weighted mean. Sent to the API in metres."
        >
          {(a) => (
            <textarea
              {...a}
              rows={4}
              placeholder={placeholder}
              value={s.feet}
              onInput={(e) => s.setFeet(e.currentTarget.value)}
            />
          )}
        </Field>
      )}
      <small class="hint">Mass, gravity and floor μ scale the reported forces, not the motion; the pressure moves the centre of friction.</small>
    </fieldset>
  );
}
