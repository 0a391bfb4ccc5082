import { StatusBadge, fmt, shortId, when } from '../components/common';
import { useGet } from '../hooks';
import type { Page, RegionListItem, SearchJob, Verification } from '../types';
import { regionSummary } from './Regions';
import { useUnits } from '../units';

function Count({ path, label, href }: { path: string; label: string; href: string }) {
  const { data } = useGet<Page<unknown>>(path, { limit: 1 });
  return (
    <a class="count card" href={href}>
      <span class="n">{data ? data.total : '…'}</span>
      <span class="what">{label}</span>
    </a>
  );
}

export function Home() {
  useUnits();
  const regions = useGet<Page<RegionListItem>>('/api/regions', { limit: 5 });
  const searches = useGet<Page<SearchJob>>('/api/searches', { limit: 5 });
  const verifications = useGet<Page<Verification>>('/api/verifications', { limit: 5 });
  return (
    <>
      <h1>Overview</h1>
      <p class="lead">
        Simulate multi-finger grasps under initial pose errors, map the permissible region R_g of a strategy, search for the
        fastest strategy whose R_g contains an error region R_a, and check both against bench trials.
      </p>
      <div class="counts">
        <Count path="/api/objects" label="objects" href="/specs?tab=objects" />
        <Count path="/api/hands" label="hands" href="/specs?tab=hands" />
        <Count path="/api/error-regions" label="error regions" href="/specs?tab=error-regions" />
        <Count path="/api/spaces" label="strategy spaces" href="/specs?tab=spaces" />
        <Count path="/api/regions" label="region jobs" href="/regions" />
        <Count path="/api/searches" label="searches" href="/searches" />
        <Count path="/api/verifications" label="verifications" href="/verifications" />
      </div>
      <div class="two-col">
        <section class="card">
          <h2>Recent region jobs</h2>
          <ul class="recent">
            {regions.data?.items.map((j) => (
              <li key={j.id}>
                <a href={`/regions/${j.id}`}>{j.name || shortId(j.id)}</a> <StatusBadge status={j.status} />{' '}
                <span class="hint">{regionSummary(j.result)}</span>
              </li>
            ))}
            {regions.data?.items.length === 0 && <li>None yet: <a href="/regions">map a region</a>.</li>}
          </ul>
        </section>
        <section class="card">
          <h2>Recent searches</h2>
          <ul class="recent">
            {searches.data?.items.map((j) => (
              <li key={j.id}>
                <a href={`/searches/${j.id}`}>{j.name || shortId(j.id)}</a> <StatusBadge status={j.status} />{' '}
                <span class="hint">
                  {j.progress.done}/{j.progress.total} trials
                  {j.result?.optimum ? `, T = ${fmt(j.result.optimum.time)} s` : ''}
                </span>
              </li>
            ))}
            {searches.data?.items.length === 0 && <li>None yet: <a href="/searches">start a search</a>.</li>}
          </ul>
        </section>
        <section class="card">
          <h2>Recent bench verifications</h2>
          <ul class="recent">
            {verifications.data?.items.map((v) => (
              <li key={v.id}>
                <a href={`/verifications/${v.id}`}>{v.name || shortId(v.id)}</a>{' '}
                <span class="hint">
                  {v.agreement.points} poses, {when(v.created_at)}
                </span>
              </li>
            ))}
            {verifications.data?.items.length === 0 && <li>None yet: <a href="/verifications">upload bench outcomes</a>.</li>}
          </ul>
        </section>
      </div>
    </>
  );
}
