import { useCallback, useEffect, useRef, useState } from 'preact/hooks';
import type { RefObject } from 'preact';
import { ApiError, get, type RequestOptions } from './api';

export interface Loaded<T> {
  data: T | null;
  error: unknown;
  loading: boolean;
  reload: () => void;
}

/** GETs `path` (with `query`) whenever they change; `path` null loads nothing. */
export function useGet<T>(path: string | null, query?: RequestOptions['query'], refresh = 0): Loaded<T> {
  const [data, setData] = useState<T | null>(null);
  const [error, setError] = useState<unknown>(null);
  const [loading, setLoading] = useState(false);
  const [tick, setTick] = useState(0);
  const key = path === null ? null : path + JSON.stringify(query ?? {});
  useEffect(() => {
    if (path === null) {
      setData(null);
      return;
    }
    const ctl = new AbortController();
    setLoading(true);
    get<T>(path, query, ctl.signal)
      .then((d) => {
        setData(d);
        setError(null);
      })
      .catch((e) => {
        if ((e as Error).name !== 'AbortError') setError(e);
      })
      .finally(() => {
        if (!ctl.signal.aborted) setLoading(false);
      });
    return () => ctl.abort();
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [key, tick, refresh]);
  const reload = useCallback(() => setTick((t) => t + 1), []);
  return { data, error, loading, reload };
}

export interface Rate {
  /** Simulations per second between the last two polls that changed the count. */
  perSecond: number | null;
}

/**
 * Polls a job every `intervalMs` while `active(job)` holds, and derives simulations per second from
 * successive `progress.simulations` readings.
 */
export function usePolledJob<J extends { status: string; progress: { simulations: number } }>(
  path: string,
  intervalMs = 1000,
): Loaded<J> & Rate {
  const [data, setData] = useState<J | null>(null);
  const [error, setError] = useState<unknown>(null);
  const [perSecond, setPerSecond] = useState<number | null>(null);
  const [tick, setTick] = useState(0);
  const last = useRef<{ at: number; simulations: number } | null>(null);
  useEffect(() => {
    let stopped = false;
    let timer: number | undefined;
    last.current = null;
    setPerSecond(null);
    const poll = async () => {
      try {
        const job = await get<J>(path);
        if (stopped) return;
        const now = performance.now();
        const prev = last.current;
        const sims = job.progress.simulations;
        if (prev && sims !== prev.simulations && now > prev.at) {
          setPerSecond(((sims - prev.simulations) * 1000) / (now - prev.at));
        }
        if (!prev || sims !== prev.simulations) last.current = { at: now, simulations: sims };
        if (job.status !== 'queued' && job.status !== 'running') setPerSecond(null);
        setData(job);
        setError(null);
        if (job.status === 'queued' || job.status === 'running') timer = window.setTimeout(poll, intervalMs);
      } catch (e) {
        if (stopped) return;
        setError(e);
        // A 404 will not heal; anything else is retried more slowly.
        if (!(e instanceof ApiError && e.status === 404)) timer = window.setTimeout(poll, intervalMs * 3);
      }
    };
    poll();
    return () => {
      stopped = true;
      if (timer !== undefined) clearTimeout(timer);
    };
  }, [path, intervalMs, tick]);
  const reload = useCallback(() => setTick((t) => t + 1), []);
  return { data, error, loading: data === null && error === null, reload, perSecond };
}

/** The element's content width, updated on resize (for responsive plots). */
export function useWidth<E extends HTMLElement>(): [RefObject<E>, number] {
  const ref = useRef<E>(null);
  const [width, setWidth] = useState(640);
  useEffect(() => {
    const el = ref.current;
    if (!el) return;
    const ro = new ResizeObserver((entries) => {
      const w = Math.floor(entries[0].contentRect.width);
      if (w > 0) setWidth(w);
    });
    ro.observe(el);
    return () => ro.disconnect();
  }, []);
  return [ref, width];
}
