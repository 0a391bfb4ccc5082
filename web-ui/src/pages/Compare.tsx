// Two regions, two verifications, or one of each side by side, with GET /api/compare's agreement on
// the poses they share.

import type { ComponentChildren } from 'preact';
import { useLocation } from 'preact-iso';
import { ErrorNote, Loading, pct, shortId, when } from '../components/common';
import { useGet } from '../hooks';
import type { Comparison, Geometry, Page, RegionJob, RegionListItem, Verification } from '../types';
import { RegionFigure, goalOf, regionSummary } from './Regions';
import { AgreementTable, BenchFigure } from './Verifications';
import { useUnits } from '../units';

function Picker({ id, label, value, onChange }: { id: string; label: string; value: string; onChange: (v: string) => void }) {
  useUnits();
  const regions = useGet<Page<RegionListItem>>('/api/regions', { status: 'completed', limit: 200 });
  const verifications = useGet<Page<Verification>>('/api/verifications', { limit: 200 });
  return (
    <div class="field">
      <label for={id}>{label}</label>
      <select id={id} value={value} onChange={(e) => onChange(e.currentTarget.value)}>
        <option value="">choose…</option>
        <optgroup label="Region jobs">
          {regions.data?.items.map((r) => (
            <option key={r.id} value={r.id}>
              {r.name || `unnamed region job of ${when(r.created_at)}`} — {regionSummary(r.result)}
            </option>
          ))}
        </optgroup>
        <optgroup label="Verifications">
          {verifications.data?.items.map((v) => (
            <option key={v.id} value={v.id}>
              {v.name || `unnamed verification of ${when(v.created_at)}`} — {v.agreement.points} poses, accuracy {pct(v.agreement.accuracy)}
            </option>
          ))}
        </optgroup>
      </select>
    </div>
  );
}

/** One side's card: what it is, linked, a line of its numbers, and its figure. */
function Side({ label, href, name, summary, children }: { label: string; href: string; name: string; summary: ComponentChildren; children: ComponentChildren }) {
  return (
    <section class="card side" aria-label={label}>
      <h2>
        {label}: <a href={href}>{name}</a>
      </h2>
      <p class="side-summary">{summary}</p>
      {children}
    </section>
  );
}

function SidePanel({ id, kind, label }: { id: string; kind: 'region' | 'verification'; label: string }) {
  useUnits();
  const region = useGet<RegionJob>(kind === 'region' ? `/api/regions/${id}` : null);
  const geometry = useGet<Geometry>(kind === 'region' ? `/api/regions/${id}/geometry` : null);
  const verification = useGet<Verification>(kind === 'verification' ? `/api/verifications/${id}` : null);
  if (kind === 'region') {
    const r = region.data;
    if (!r) return <Loading what="the region" error={region.error} />;
    return (
      <Side label={label} href={`/regions/${r.id}`} name={r.name || shortId(r.id)} summary={regionSummary(r.result)}>
        {r.result && (
          <RegionFigure id={`cmp-${label}`} result={r.result} geometry={geometry.data} goal={goalOf(r.spec)} replay={false} />
        )}
      </Side>
    );
  }
  const v = verification.data;
  if (!v) return <Loading what="the verification" error={verification.error} />;
  const a = v.agreement;
  return (
    <Side
      label={label}
      href={`/verifications/${v.id}`}
      name={v.name || shortId(v.id)}
      summary={`${a.points} poses; accuracy ${pct(a.accuracy)}, IoU ${pct(a.iou)} against its region`}
    >
      <BenchFigure v={v} />
    </Side>
  );
}

export function ComparePage() {
  const { query, route } = useLocation();
  const a = query.a ?? '';
  const b = query.b ?? '';
  const set = (k: 'a' | 'b', v: string) => {
    const q = new URLSearchParams({ ...(a ? { a } : {}), ...(b ? { b } : {}) });
    if (v) q.set(k, v);
    else q.delete(k);
    route(`/compare?${q.toString()}`, true);
  };
  const cmp = useGet<Comparison>(a && b ? '/api/compare' : null, { a, b });
  const c = cmp.data;
  return (
    <>
      <h1>Compare</h1>
      <section class="card" aria-label="Choose what to compare">
        <div class="row">
          <Picker id="cmp-a" label="First (read as the prediction)" value={a} onChange={(v) => set('a', v)} />
          <Picker id="cmp-b" label="Second (read as the observation)" value={b} onChange={(v) => set('b', v)} />
        </div>
        <ErrorNote error={cmp.error} />
        {c && (
          <div class="comparison">
            <p>
              {c.comparison.shared} shared poses ({c.comparison.a_points} in the first, {c.comparison.b_points} in the second);
              permissible in the first only: <strong class="only-a">{c.comparison.only_a.length}</strong>, in the second
              only: <strong class="only-b">{c.comparison.only_b.length}</strong>.
            </p>
            <AgreementTable a={c.comparison.agreement} caption="On the shared poses" />
            <p class="hint">
              First: {c.a.kind} with {c.a.permissible} of {c.a.points} poses permissible ({pct(c.a.points ? c.a.permissible / c.a.points : NaN)});
              second: {c.b.kind} with {c.b.permissible} of {c.b.points} ({pct(c.b.points ? c.b.permissible / c.b.points : NaN)}).
            </p>
          </div>
        )}
      </section>
      {c && (
        <div class="side-by-side">
          <SidePanel id={c.a.id} kind={c.a.kind} label="First" />
          <SidePanel id={c.b.id} kind={c.b.kind} label="Second" />
        </div>
      )}
    </>
  );
}
