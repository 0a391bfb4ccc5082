import { useGet } from '../hooks';
import type { Page } from '../types';
import { shortId } from './common';
import { Field, type FieldProps } from './form';
import { useUnits } from '../units';

interface SpecSelectProps {
  path: string;
  value: string;
  onChange: (id: string) => void;
  /** The first option's text, for a choice that may be left empty. */
  optional?: string;
  describe?: (item: { id: string; name: string; [k: string]: unknown }) => string;
  refresh?: number;
  query?: Record<string, string>;
}

/** A select over a stored collection (newest first, up to 200), by id. */
export function SpecSelect({
  path,
  value,
  onChange,
  aria,
  optional,
  describe,
  refresh = 0,
  query,
}: SpecSelectProps & { aria: Record<string, string> }) {
  // Descriptions may show lengths: drawn anew in a new unit choice.
  useUnits();
  const { data, error } = useGet<Page<{ id: string; name: string; [k: string]: unknown }>>(
    path,
    { limit: 200, ...query },
    refresh,
  );
  const items = data?.items ?? [];
  return (
    <select {...aria} value={value} onChange={(e) => onChange(e.currentTarget.value)}>
      <option value="">{optional ?? (error ? 'could not load the list' : items.length ? 'choose…' : 'none stored yet')}</option>
      {items.map((i) => (
        <option key={i.id} value={i.id}>
          {describe ? describe(i) : `${i.name || 'unnamed'} (${shortId(i.id)})`}
        </option>
      ))}
    </select>
  );
}

/** A Field choosing a stored specification (or job) by id. */
export function SpecField({ label, pointer, deep, hint, class: cls, ...select }: Omit<FieldProps, 'children'> & SpecSelectProps) {
  return (
    <Field label={label} pointer={pointer} deep={deep} hint={hint} class={cls}>
      {(a) => <SpecSelect {...select} aria={a} />}
    </Field>
  );
}
