// Labelled form controls that show the server's field errors beside the field they name: each control
// carries the JSON pointer of its value in the request body, and reads the errors of the last answer.

import { createContext, type ComponentChildren } from 'preact';
import { useContext, useState } from 'preact/hooks';
import { ApiError, messageOf } from '../api';
import type { FieldError } from '../types';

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

/** Parses "x, y" pairs (one per line or separated by ;) into points; throws a labelled Error. */
export function parsePoints(text: string): [number, number][] {
  const pts: [number, number][] = [];
  const parts = text
    .split(/[\n;]+/)
    .map((s) => s.trim())
    .filter(Boolean);
  for (const p of parts) {
    const xy = p
      .replace(/[[\]()]/g, '')
      .split(/[,\s]+/)
      .filter(Boolean)
      .map(Number);
    if (xy.length !== 2 || xy.some((v) => !Number.isFinite(v))) {
      throw new Error(`"${p}" is not a vertex "x, y"`);
    }
    pts.push([xy[0], xy[1]]);
  }
  return pts;
}

export function formatPoints(pts: [number, number][]): string {
  return pts.map(([x, y]) => `${+x.toPrecision(6)}, ${+y.toPrecision(6)}`).join('\n');
}
