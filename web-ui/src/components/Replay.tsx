// Replays one grasp of a region's scenario: GET /api/regions/{id}/replay gives the trajectory, which is
// animated with requestAnimationFrame (play/pause, a time slider and a speed choice).

import { useEffect, useMemo, useRef, useState } from 'preact/hooks';
import { get, messageOf } from '../api';
import { MM, extentOf, replayFrame } from '../plots';
import type { Geometry, Point, Pose, RegionResult, SimulationResult } from '../types';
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

  return (
    <section class="card replay" aria-label="Grasp replay">
      <h3>
        Replay from x = {fmt(pose.x * MM)} mm, y = {fmt(pose.y * MM)} mm
        {pose.theta ? `, θ = ${fmt((pose.theta * 180) / Math.PI)}°` : ''}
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
        </>
      )}
    </section>
  );
}
