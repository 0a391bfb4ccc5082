// Replays one grasp of a region's scenario: GET /api/regions/{id}/replay gives the trajectory, which is
// animated with requestAnimationFrame (play/pause, a time slider and a speed choice). Each frame draws the
// contacts' forces with their friction cones coloured by mode, and the object's centre of friction.

import { useEffect, useMemo, useRef, useState } from 'preact/hooks';
import { get, messageOf } from '../api';
import { CONTACT_MODES, COF_COLOR, extentOf, modeColor, replayFrame } from '../plots';
import { show, toShown, unitOf, useUnits } from '../units';
import type { Contact, Geometry, Point, Pose, RegionResult, SimulationResult, TrajectoryPoint } from '../types';
import { PlotBox, fmt } from './common';

export interface ReplayPose {
  x: number;
  y: number;
  theta: number;
}

function transform(outline: Point[], goal: Pose, pose: Pose): Point[] {
  const cg = Math.cos(-goal.theta);
  const sg = Math.sin(-goal.theta);
  const cp = Math.cos(pose.theta);
  const sp = Math.sin(pose.theta);
  return outline.map(([wx, wy]) => {
    const dx = wx - goal.x;
    const dy = wy - goal.y;
    const qx = cg * dx - sg * dy;
    const qy = sg * dx + cg * dy;
    return [cp * qx - sp * qy + pose.x, sp * qx + cp * qy + pose.y];
  });
}

/** The object frame point `p` (m) in the world at `pose`. */
function toWorld(p: Point, pose: Pose): Point {
  const c = Math.cos(pose.theta);
  const s = Math.sin(pose.theta);
  return [c * p[0] - s * p[1] + pose.x, s * p[0] + c * p[1] + pose.y];
}

/** The largest contact force magnitude of a trajectory (N), 0 without forces. */
function maxForce(traj: TrajectoryPoint[]): number {
  let m = 0;
  for (const s of traj) for (const c of s.contacts ?? []) m = Math.max(m, Math.hypot(c.force, c.tangent_force));
  return m;
}

/** How far out the object reaches from its centroid (m): the longest force arrow is drawn this long. */
function objectReach(outline: Point[]): number {
  if (!outline.length) return 0.01;
  const cx = outline.reduce((a, p) => a + p[0], 0) / outline.length;
  const cy = outline.reduce((a, p) => a + p[1], 0) / outline.length;
  return Math.max(...outline.map(([x, y]) => Math.hypot(x - cx, y - cy))) || 0.01;
}

/** Contact samples of a trajectory by mode. */
function modeCounts(traj: TrajectoryPoint[]): Record<string, number> {
  const n: Record<string, number> = { sticking: 0, sliding: 0, separating: 0 };
  for (const s of traj) for (const c of s.contacts ?? []) n[c.mode] = (n[c.mode] ?? 0) + 1;
  return n;
}

function ContactLegend({ forceMax, frictional }: { forceMax: number; frictional: boolean }) {
  return (
    <ul class="contact-legend" aria-label="Legend of the replay">
      {CONTACT_MODES.map((m) => (
        <li key={m.mode}>
          <svg width="26" height="14" aria-hidden="true">
            {m.mode === 'separating' ? (
              <circle cx="13" cy="7" r="4" fill="white" stroke={m.color} stroke-width="1.5" />
            ) : (
              <>
                <path d="M2 7 L24 1 L24 13 Z" fill={m.color} fill-opacity="0.18" stroke={m.color} stroke-dasharray="3,2" />
                <path d="M2 7 L22 7" stroke={m.color} stroke-width="2.2" />
                <path d="M17 4 L23 7 L17 10" fill="none" stroke={m.color} stroke-width="2" />
              </>
            )}
          </svg>
          {m.label}
        </li>
      ))}
      <li>
        <svg width="26" height="14" aria-hidden="true">
          <circle cx="13" cy="7" r="5" fill="white" stroke={COF_COLOR} stroke-width="1.5" />
          <path d="M8 7 H18 M13 2 V12" stroke={COF_COLOR} stroke-width="1.5" />
        </svg>
        centre of friction
      </li>
      <li class="hint">
        Arrows: the force on the object, normal + tangential; {frictional ? 'dashed triangles: friction cones ±atan μ_c about the normal, scaled with the force; ' : ''}
        the longest arrow is {fmt(forceMax)} N.
      </li>
    </ul>
  );
}

function ContactTable({ contacts }: { contacts: Contact[] }) {
  if (!contacts.length) return <p class="hint contact-none">No finger touches the object at this instant.</p>;
  return (
    <div class="table-scroll">
      <table class="contacts">
        <caption>Contacts at this instant (f_n normal, f_t tangential force)</caption>
        <thead>
          <tr>
            <th scope="col">finger</th>
            <th scope="col">mode</th>
            <th scope="col">f_n [N]</th>
            <th scope="col">f_t [N]</th>
            <th scope="col">|f_t| / f_n</th>
            <th scope="col">μ_c</th>
          </tr>
        </thead>
        <tbody>
          {contacts.map((c) => (
            <tr key={c.finger} class={`contact-${c.mode}`}>
              <td>{c.finger + 1}</td>
              <td>
                <span class="mode-swatch" style={{ background: modeColor(c.mode) }} aria-hidden="true" /> {c.mode}
              </td>
              <td>{fmt(c.force)}</td>
              <td>{fmt(c.tangent_force)}</td>
              <td>{c.force > 0 ? fmt(Math.abs(c.tangent_force) / c.force) : '—'}</td>
              <td>{fmt(c.friction)}</td>
            </tr>
          ))}
        </tbody>
      </table>
    </div>
  );
}

/** The last sample at or before t. */
function sampleAt(times: number[], t: number): number {
  let lo = 0;
  let hi = times.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

export function Replay({
  regionId,
  pose,
  geometry,
  goal,
  result,
}: {
  regionId: string;
  pose: ReplayPose;
  geometry: Geometry;
  goal: Pose;
  result: RegionResult | null;
}) {
  const units = useUnits();
  const [sim, setSim] = useState<SimulationResult | null>(null);
  const [error, setError] = useState<unknown>(null);
  const [t, setT] = useState(0);
  const [playing, setPlaying] = useState(false);
  const [speed, setSpeed] = useState(1);
  const raf = useRef<number | null>(null);
  const last = useRef<number | null>(null);

  useEffect(() => {
    const ctl = new AbortController();
    setSim(null);
    setError(null);
    setT(0);
    setPlaying(false);
    get<SimulationResult>(`/api/regions/${regionId}/replay`, { x: pose.x, y: pose.y, theta: pose.theta }, ctl.signal)
      .then((s) => {
        setSim(s);
        setPlaying(true);
      })
      .catch((e) => {
        if ((e as Error).name !== 'AbortError') setError(e);
      });
    return () => ctl.abort();
  }, [regionId, pose.x, pose.y, pose.theta]);

  const traj = sim?.trajectory ?? [];
  const times = useMemo(() => traj.map((s) => s.t), [traj]);
  const end = times.length ? times[times.length - 1] : 0;

  useEffect(() => {
    if (!playing || !traj.length) return;
    const step = (now: number) => {
      const prev = last.current;
      last.current = now;
      if (prev !== null) {
        setT((old) => {
          const next = old + ((now - prev) / 1000) * speed;
          if (next >= end) {
            setPlaying(false);
            return end;
          }
          return next;
        });
      }
      raf.current = requestAnimationFrame(step);
    };
    raf.current = requestAnimationFrame(step);
    return () => {
      if (raf.current !== null) cancelAnimationFrame(raf.current);
      raf.current = null;
      last.current = null;
    };
  }, [playing, speed, end, traj.length]);

  const domain = useMemo(() => extentOf(result, geometry), [result, geometry]);
  const k = traj.length ? sampleAt(times, t) : 0;
  const sample = traj[k];
  const trace = useMemo(() => traj.slice(0, k + 1).map((s) => [s.pose.x, s.pose.y] as Point), [traj, k]);
  const forceMax = useMemo(() => maxForce(traj), [traj]);
  const counts = useMemo(() => modeCounts(traj), [traj]);
  const frictional = useMemo(() => traj.some((s) => (s.contacts ?? []).some((c) => c.friction > 0)), [traj]);
  const forceScale = forceMax > 0 ? objectReach(geometry.object) / forceMax : undefined;
  const cof = sim?.centre_of_friction ?? [0, 0];

  return (
    <section class="card replay" aria-label="Grasp replay">
      <h3>
        Replay from x = {show('length', pose.x, units)}, y = {show('length', pose.y, units)}
        {pose.theta ? `, θ = ${show('angle', pose.theta, units)}` : ''}
      </h3>
      {error ? (
        <p class="error-note" role="alert">
          {messageOf(error)}
        </p>
      ) : null}
      {!sim && !error && <p aria-live="polite">Simulating…</p>}
      {sim && (
        <>
          <p class="replay-outcome" aria-live="polite">
            Outcome: <strong class={`outcome-${sim.outcome}`}>{sim.outcome}</strong> at t = {fmt(sim.time)} s ({sim.steps} steps,{' '}
            {traj.length} samples)
          </p>
          <dl class="facts replay-facts">
            <div>
              <dt>Wedged</dt>
              <dd class={`wedged ${sim.wedged ? 'yes' : sim.unproved_wedge ? 'unproved' : 'no'}`}>
                {sim.wedged
                  ? 'yes: the friction cones locked the object'
                  : sim.unproved_wedge
                    ? 'not proved: no contact mode fits where the fingers stopped, but no certificate shows that none does'
                    : 'no'}
              </dd>
            </div>
            <div>
              <dt>Ambiguous solves</dt>
              <dd class="ambiguous">{sim.ambiguous_solves ?? 0}</dd>
            </div>
            <div>
              <dt>Centre of friction (object frame)</dt>
              <dd class="cof">
                ({fmt(toShown('length', cof[0], units))}, {fmt(toShown('length', cof[1], units))}) {unitOf('length', units)}
              </dd>
            </div>
            <div>
              <dt>Contact samples</dt>
              <dd class="mode-counts">
                {CONTACT_MODES.map((m, i) => (
                  <span key={m.mode} class={`count-${m.mode}`}>
                    {i > 0 ? ' · ' : ''}
                    <span style={{ color: m.color }}>{counts[m.mode] ?? 0}</span> {m.mode}
                  </span>
                ))}
              </dd>
            </div>
          </dl>
          {sample && (
            <PlotBox
              label="Replay animation"
              class="replay-plot"
              deps={[k, domain]}
              render={(width) =>
                replayFrame({
                  geometry,
                  object: transform(geometry.object, goal, sample.pose),
                  fingers: sample.fingers,
                  trace,
                  domain,
                  width: Math.min(width, 560),
                  t: sample.t,
                  contacts: sample.contacts ?? [],
                  forceScale,
                  cof: toWorld(cof, sample.pose),
                })
              }
            />
          )}
          <div class="replay-controls">
            <button
              type="button"
              onClick={() => {
                if (!playing && t >= end) setT(0);
                setPlaying(!playing);
              }}
              aria-pressed={playing}
            >
              {playing ? 'Pause' : t >= end ? 'Replay' : 'Play'}
            </button>
            <label for="replay-time">Time</label>
            <input
              id="replay-time"
              type="range"
              min={0}
              max={end}
              step={end / 500 || 0.01}
              value={t}
              onInput={(e) => {
                setPlaying(false);
                setT(Number(e.currentTarget.value));
              }}
              aria-valuetext={`${t.toFixed(2)} seconds`}
            />
            <label for="replay-speed">Speed</label>
            <select id="replay-speed" value={speed} onChange={(e) => setSpeed(Number(e.currentTarget.value))}>
              {[0.25, 0.5, 1, 2, 4].map((s) => (
                <option key={s} value={s}>
                  {s}×
                </option>
              ))}
            </select>
          </div>
          <ContactLegend forceMax={forceMax} frictional={frictional} />
          {sample && <ContactTable contacts={sample.contacts ?? []} />}
        </>
      )}
    </section>
  );
}
