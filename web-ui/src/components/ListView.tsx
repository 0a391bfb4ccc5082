// A filterable, paged list of any collection of the API (`{items, total, offset, limit}`).

import type { ComponentChildren } from 'preact';
import { useEffect, useState } from 'preact/hooks';
import { useGet } from '../hooks';
import type { Page } from '../types';
import { ErrorNote, StatusBadge, shortId, when } from './common';
import { useId } from './form';
import { useUnits } from '../units';

export interface Column<T> {
  label: string;
  cell: (item: T) => ComponentChildren;
  class?: string;
}

export interface Filter {
  /** The query parameter. */
  param: string;
  label: string;
  /** Options for a select; a text input without. */
  options?: { value: string; label: string }[];
  placeholder?: string;
}

export function ListView<T extends { id: string }>({
  title,
  path,
  columns,
  filters = [],
  pageSize = 10,
  refresh = 0,
  empty = 'Nothing yet.',
  actions,
  initial,
}: {
  title: string;
  path: string;
  columns: Column<T>[];
  filters?: Filter[];
  pageSize?: number;
  /** Bump to reload. */
  refresh?: number;
  empty?: string;
  actions?: (item: T, reload: () => void) => ComponentChildren;
  /** The filters' values at first. */
  initial?: Record<string, string>;
}) {
  // Cells may show lengths and angles: drawn anew in a new unit choice.
  useUnits();
  const [offset, setOffset] = useState(0);
  const [values, setValues] = useState<Record<string, string>>(initial ?? {});
  const base = useId('list');
  const query: Record<string, string | number> = { offset, limit: pageSize, ...values };
  const { data, error, loading, reload } = useGet<Page<T>>(path, query, refresh);
  // Live jobs in view: refresh the page of the list while any is queued or running.
  const live = data?.items.some((i) => {
    const st = (i as { status?: string }).status;
    return st === 'queued' || st === 'running';
  });
  useEffect(() => {
    if (!live) return;
    const t = window.setTimeout(reload, 2000);
    return () => clearTimeout(t);
  }, [live, data, reload]);
  const total = data?.total ?? 0;
  const from = total === 0 ? 0 : offset + 1;
  const to = Math.min(offset + pageSize, total);
  const set = (param: string, v: string) => {
    setOffset(0);
    setValues((old) => {
      const next = { ...old };
      if (v) next[param] = v;
      else delete next[param];
      return next;
    });
  };
  return (
    <section class="card list" aria-labelledby={`${base}-h`}>
      <h2 id={`${base}-h`}>{title}</h2>
      {filters.length > 0 && (
        <div class="filters" role="search" aria-label={`Filter ${title}`}>
          {filters.map((f) => {
            const id = `${base}-${f.param}`;
            return (
              <div class="field inline" key={f.param}>
                <label for={id}>{f.label}</label>
                {f.options ? (
                  <select id={id} value={values[f.param] ?? ''} onChange={(e) => set(f.param, e.currentTarget.value)}>
                    <option value="">any</option>
                    {f.options.map((o) => (
                      <option key={o.value} value={o.value}>
                        {o.label}
                      </option>
                    ))}
                  </select>
                ) : (
                  <input
                    id={id}
                    type="search"
                    placeholder={f.placeholder}
                    value={values[f.param] ?? ''}
                    onInput={(e) => set(f.param, e.currentTarget.value)}
                  />
                )}
              </div>
            );
          })}
        </div>
      )}
      <ErrorNote error={error} />
      <div class="table-wrap">
        <table aria-busy={loading ? 'true' : 'false'}>
          <thead>
            <tr>
              {columns.map((c) => (
                <th key={c.label} scope="col" class={c.class}>
                  {c.label}
                </th>
              ))}
              {actions && (
                <th scope="col">
                  <span class="visually-hidden">Actions</span>
                </th>
              )}
            </tr>
          </thead>
          <tbody>
            {data?.items.map((item) => (
              <tr key={item.id}>
                {columns.map((c) => (
                  <td key={c.label} class={c.class} data-label={c.label}>
                    {c.cell(item)}
                  </td>
                ))}
                {actions && <td class="actions">{actions(item, reload)}</td>}
              </tr>
            ))}
            {data && data.items.length === 0 && (
              <tr>
                <td colSpan={columns.length + (actions ? 1 : 0)} class="empty">
                  {empty}
                </td>
              </tr>
            )}
          </tbody>
        </table>
      </div>
      <div class="pager" aria-label={`${title} pages`}>
        <button type="button" class="secondary" disabled={offset === 0} onClick={() => setOffset(Math.max(0, offset - pageSize))}>
          ← Previous
        </button>
        <span aria-live="polite">
          {from}–{to} of {total}
        </span>
        <button
          type="button"
          class="secondary"
          disabled={offset + pageSize >= total}
          onClick={() => setOffset(offset + pageSize)}
        >
          Next →
        </button>
        <button type="button" class="secondary" onClick={reload} aria-label={`Reload ${title}`}>
          ↻
        </button>
      </div>
    </section>
  );
}

/** The statuses a job list can be filtered by. */
const STATUS_OPTIONS = ['queued', 'running', 'completed', 'failed', 'cancelled'].map((s) => ({ value: s, label: s }));

/**
 * A list of one kind of job, filterable by status: each job by its name, linked to its page, its status,
 * `columns`, and when it was created.
 */
export function JobList<J extends { id: string; name: string; status: string; created_at: string }>({
  title,
  kind,
  label,
  columns,
}: {
  title: string;
  /** The collection: `/api/{kind}` in the API, `/{kind}/{id}` a job's page. */
  kind: 'regions' | 'searches' | 'calibrations' | 'designs';
  /** The heading of the column of names. */
  label: string;
  columns: Column<J>[];
}) {
  return (
    <ListView<J>
      title={title}
      path={`/api/${kind}`}
      filters={[{ param: 'status', label: 'Status', options: STATUS_OPTIONS }]}
      columns={[
        { label, cell: (j) => <a href={`/${kind}/${j.id}`}>{j.name || shortId(j.id)}</a> },
        { label: 'Status', cell: (j) => <StatusBadge status={j.status} /> },
        ...columns,
        { label: 'Created', cell: (j) => when(j.created_at) },
      ]}
    />
  );
}
