import type { ComponentChildren } from 'preact';
import { useEffect, useRef } from 'preact/hooks';
import { messageOf } from '../api';
import { useWidth } from '../hooks';
import { fmt, paramsText, useUnits } from '../units';

export { fmt, paramsText };

/** A Plot figure that re-renders when its width or `deps` change; `label` names it for screen readers. */
export function PlotBox({
  render,
  deps,
  label,
  class: cls,
  onPlot,
}: {
  render: (width: number) => Element | null;
  deps: unknown[];
  label: string;
  class?: string;
  /** Called with each new figure (to attach listeners). */
  onPlot?: (el: Element) => void;
}) {
  const [ref, width] = useWidth<HTMLDivElement>();
  // Figures are drawn in the chosen length unit: drawn anew when it changes.
  const units = useUnits();
  const inner = useRef<HTMLDivElement>(null);
  useEffect(() => {
    const host = inner.current;
    if (!host) return;
    const el = render(width);
    host.replaceChildren(...(el ? [el] : []));
    if (el && onPlot) onPlot(el);
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [width, units, ...deps]);
  return (
    <figure class={`plot ${cls ?? ''}`} ref={ref} aria-label={label} role="group">
      <div ref={inner} />
    </figure>
  );
}

export function ErrorNote({ error }: { error: unknown }) {
  if (!error) return null;
  return (
    <p class="error-note" role="alert">
      {messageOf(error)}
    </p>
  );
}

/** Says that `what` is loading, or the error that stopped it. */
export function Loading({ what, error }: { what: string; error?: unknown }) {
  if (error) return <ErrorNote error={error} />;
  return (
    <p class="loading" aria-live="polite">
      Loading {what}…
    </p>
  );
}

export function StatusBadge({ status }: { status: string }) {
  return <span class={`badge status-${status}`}>{status}</span>;
}

export function Section({ title, children, id }: { title: ComponentChildren; children: ComponentChildren; id?: string }) {
  return (
    <section class="card" aria-labelledby={id ? `${id}-h` : undefined}>
      <h2 id={id ? `${id}-h` : undefined}>{title}</h2>
      {children}
    </section>
  );
}

export function pct(v: number | null | undefined): string {
  if (v === null || v === undefined || Number.isNaN(v)) return '—';
  return `${(v * 100).toFixed(1)} %`;
}

export function shortId(id: string): string {
  return id.slice(0, 8);
}

export function when(ts: string | null | undefined): string {
  if (!ts) return '—';
  const d = new Date(ts);
  return Number.isNaN(d.getTime()) ? ts : d.toLocaleString();
}

/** Export links. */
export function Exports({ links }: { links: { href: string; label: string }[] }) {
  return (
    <nav class="exports" aria-label="Exports">
      {links.map((l) => (
        <a key={l.href} class="button secondary" href={l.href} download>
          {l.label}
        </a>
      ))}
    </nav>
  );
}
