// The page frame: the navigation, the API token setting, and the banner for 401/403 answers.

import { Fragment, type ComponentChildren } from 'preact';
import { useEffect, useState } from 'preact/hooks';
import { useLocation } from 'preact-iso';
import { ApiError, getToken, onAuthProblem, onTokenChange, setToken } from '../api';
import { type Units, setUnits, useUnits } from '../units';

const NAV = [
  { href: '/', label: 'Overview' },
  { href: '/specs', label: 'Specifications' },
  { href: '/regions', label: 'Regions' },
  { href: '/searches', label: 'Searches' },
  { href: '/verifications', label: 'Bench' },
  { href: '/calibrations', label: 'Calibrations' },
  { href: '/designs', label: 'Designs' },
  { href: '/compare', label: 'Compare' },
];

function TokenSettings() {
  const [saved, setSaved] = useState(getToken());
  const [value, setValue] = useState(saved);
  const [note, setNote] = useState('');
  useEffect(() => onTokenChange(() => setSaved(getToken())), []);
  const save = (e: Event) => {
    e.preventDefault();
    setToken(value);
    setNote(value.trim() ? 'Token saved in this browser.' : 'Token cleared.');
  };
  return (
    <details class="settings">
      <summary>
        Settings <span class={`token-state ${saved ? 'set' : ''}`}>{saved ? 'token set' : 'no token'}</span>
      </summary>
      <form onSubmit={save} class="token-form" aria-label="API token settings">
        <label for="api-token">API token</label>
        <input
          id="api-token"
          type="password"
          autoComplete="off"
          spellcheck={false}
          value={value}
          onInput={(e) => setValue(e.currentTarget.value)}
          aria-describedby="api-token-hint"
        />
        <small id="api-token-hint" class="hint">
          Sent as <code>Authorization: Bearer …</code> with every request and kept in this browser's local
          storage. Create one with <code>grasplab token create --name NAME</code>.
        </small>
        <div class="form-actions">
          <button type="submit">Save token</button>
          <button
            type="button"
            class="secondary"
            onClick={() => {
              setValue('');
              setToken('');
              setNote('Token cleared.');
            }}
          >
            Clear token
          </button>
          <span role="status">{note}</span>
        </div>
      </form>
    </details>
  );
}

/** The header's unit pickers: the quantity, what its select is named, its tooltip and its choices. */
const UNIT_PICKERS: { quantity: keyof Units; name: string; title: string; options: Record<string, string> }[] = [
  { quantity: 'length', name: 'Length unit', title: 'Lengths in mm or m (speeds per second)', options: { mm: 'mm, mm/s', m: 'm, m/s' } },
  { quantity: 'angle', name: 'Angle unit', title: 'Angles in degrees or radians (rates per second)', options: { deg: 'deg, deg/s', rad: 'rad, rad/s' } },
];

/** The unit choice (units.ts): kept in this browser, applied to every length, angle and rate shown or typed. */
function UnitSettings() {
  const u = useUnits();
  return (
    <form class="unit-settings" aria-label="Units" onSubmit={(e) => e.preventDefault()}>
      <span class="unit-title" aria-hidden="true">
        Units
      </span>
      {UNIT_PICKERS.map(({ quantity, name, title, options }) => (
        <Fragment key={quantity}>
          <label for={`unit-${quantity}`} class="visually-hidden">
            {name}
          </label>
          <select
            id={`unit-${quantity}`}
            value={u[quantity]}
            onChange={(e) => setUnits({ [quantity]: e.currentTarget.value } as Partial<Units>)}
            title={title}
          >
            {Object.entries(options).map(([value, label]) => (
              <option key={value} value={value}>
                {label}
              </option>
            ))}
          </select>
        </Fragment>
      ))}
    </form>
  );
}

function AuthBanner() {
  const [problem, setProblem] = useState<ApiError | null>(null);
  useEffect(() => onAuthProblem(setProblem), []);
  if (!problem) return null;
  return (
    <div class="auth-banner" role="alert">
      <strong>{problem.status === 401 ? 'Not authorised (401).' : 'Forbidden (403).'}</strong>{' '}
      {problem.status === 401
        ? 'This action needs a valid API token: open Settings and enter one.'
        : 'The API token in Settings may not do this.'}{' '}
      <span class="detail">{problem.detail}</span>
      <button type="button" class="secondary small" onClick={() => setProblem(null)} aria-label="Dismiss">
        ×
      </button>
    </div>
  );
}

export function Layout({ children }: { children: ComponentChildren }) {
  const { path } = useLocation();
  const current = (href: string) => (href === '/' ? path === '/' : path === href || path.startsWith(href + '/'));
  return (
    <>
      <a class="skip" href="#main">
        Skip to content
      </a>
      <header class="top">
        <div class="brand">
          <a href="/">grasplab</a>
          <span class="tagline">robust grasping strategies under pose errors</span>
        </div>
        <nav aria-label="Main">
          <ul>
            {NAV.map((n) => (
              <li key={n.href}>
                <a href={n.href} aria-current={current(n.href) ? 'page' : undefined}>
                  {n.label}
                </a>
              </li>
            ))}
            <li>
              <a href="/api/docs" target="_blank" rel="noopener">
                API
              </a>
            </li>
          </ul>
        </nav>
        <UnitSettings />
        <TokenSettings />
      </header>
      <AuthBanner />
      <main id="main" tabIndex={-1}>
        {children}
      </main>
    </>
  );
}
