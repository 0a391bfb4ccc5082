// The page frame: the navigation, the API token setting, and the banner for 401/403 answers.

import type { ComponentChildren } from 'preact';
import { useEffect, useState } from 'preact/hooks';
import { useLocation } from 'preact-iso';
import { ApiError, getToken, onAuthProblem, onTokenChange, setToken } from '../api';
import { type AngleUnit, type LengthUnit, setUnits, useUnits } from '../units';

const NAV = [
  { href: '/', label: 'Overview' },
  { href: '/specs', label: 'Specifications' },
  { href: '/regions', label: 'Regions' },
  { href: '/searches', label: 'Searches' },
  { href: '/verifications', label: 'Bench' },
  { href: '/calibrations', label: 'Calibrations' },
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

/** The unit choice (units.ts): kept in this browser, applied to every length, angle and rate shown or typed. */
function UnitSettings() {
  const u = useUnits();
  return (
    <form class="unit-settings" aria-label="Units" onSubmit={(e) => e.preventDefault()}>
      <span class="unit-title" aria-hidden="true">
        Units
      </span>
      <label for="unit-length" class="visually-hidden">
        Length unit
      </label>
      <select id="unit-length" value={u.length} onChange={(e) => setUnits({ length: e.currentTarget.value as LengthUnit })} title="Lengths in mm or m (speeds per second)">
        <option value="mm">mm, mm/s</option>
        <option value="m">m, m/s</option>
      </select>
      <label for="unit-angle" class="visually-hidden">
        Angle unit
      </label>
      <select id="unit-angle" value={u.angle} onChange={(e) => setUnits({ angle: e.currentTarget.value as AngleUnit })} title="Angles in degrees or radians (rates per second)">
        <option value="deg">deg, deg/s</option>
        <option value="rad">rad, rad/s</option>
      </select>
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
