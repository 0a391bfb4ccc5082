// The one way the dashboard talks to the service: JSON over fetch, the API token on every request,
// problem+json errors turned into ApiError (with their field pointers), 401/403 announced to the header.

import type { FieldError, Problem } from './types';

const TOKEN_KEY = 'grasplab.token';

type Listener = () => void;
const tokenListeners = new Set<Listener>();
const authListeners = new Set<(problem: ApiError | null) => void>();

/** The API token kept in localStorage (empty when none is set). */
export function getToken(): string {
  try {
    return localStorage.getItem(TOKEN_KEY) ?? '';
  } catch {
    return '';
  }
}

export function setToken(token: string): void {
  const t = token.trim();
  try {
    if (t) localStorage.setItem(TOKEN_KEY, t);
    else localStorage.removeItem(TOKEN_KEY);
  } catch {
    // Storage may be disabled (private mode): the token then lasts for this page only.
  }
  memoryToken = t;
  tokenListeners.forEach((l) => l());
  authListeners.forEach((l) => l(null));
}

let memoryToken = getToken();

export function onTokenChange(l: Listener): () => void {
  tokenListeners.add(l);
  return () => tokenListeners.delete(l);
}

/** Called with the error of every 401/403 answer, and with null when the token changes. */
export function onAuthProblem(l: (problem: ApiError | null) => void): () => void {
  authListeners.add(l);
  return () => authListeners.delete(l);
}

/** A failed request: the problem document's fields, or a network failure (status 0). */
export class ApiError extends Error {
  status: number;
  title: string;
  detail: string;
  errors: FieldError[];

  constructor(problem: Problem) {
    super(problem.detail || problem.title);
    this.status = problem.status;
    this.title = problem.title;
    this.detail = problem.detail;
    this.errors = problem.errors ?? [];
  }

  /** Field errors whose pointer is `pointer` or lies below it. */
  at(pointer: string): FieldError[] {
    return this.errors.filter((e) => e.pointer === pointer || e.pointer.startsWith(pointer + '/'));
  }
}

export interface RequestOptions {
  body?: unknown;
  /** A raw body (CSV upload) with its content type. */
  raw?: { data: BodyInit; contentType: string };
  query?: Record<string, string | number | boolean | undefined | null>;
  signal?: AbortSignal;
  headers?: Record<string, string>;
}

export function url(path: string, query?: RequestOptions['query']): string {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(query ?? {})) {
    if (v !== undefined && v !== null && v !== '') q.set(k, String(v));
  }
  const s = q.toString();
  return s ? `${path}?${s}` : path;
}

function authHeaders(): Record<string, string> {
  const t = memoryToken || getToken();
  return t ? { authorization: `Bearer ${t}` } : {};
}

async function problemOf(res: Response): Promise<ApiError> {
  const text = await res.text();
  let problem: Problem = { title: res.statusText || 'Error', status: res.status, detail: text.slice(0, 300) };
  try {
    const parsed = JSON.parse(text);
    if (parsed && typeof parsed === 'object') problem = { ...problem, ...parsed, status: res.status };
  } catch {
    // Not JSON: keep the text.
  }
  if (!problem.detail) problem.detail = problem.title;
  return new ApiError(problem);
}

/** A request; resolves to the parsed JSON body (or null for an empty one), rejects with ApiError. */
export async function request<T>(method: string, path: string, opts: RequestOptions = {}): Promise<T> {
  const headers: Record<string, string> = { accept: 'application/json', ...authHeaders(), ...opts.headers };
  let body: BodyInit | undefined;
  if (opts.raw) {
    headers['content-type'] = opts.raw.contentType;
    body = opts.raw.data;
  } else if (opts.body !== undefined) {
    headers['content-type'] = 'application/json';
    body = JSON.stringify(opts.body);
  }
  let res: Response;
  try {
    res = await fetch(url(path, opts.query), { method, headers, body, signal: opts.signal });
  } catch (e) {
    if ((e as Error).name === 'AbortError') throw e;
    throw new ApiError({ title: 'Network error', status: 0, detail: `the service did not answer (${(e as Error).message})` });
  }
  if (!res.ok) {
    const err = await problemOf(res);
    if (res.status === 401 || res.status === 403) authListeners.forEach((l) => l(err));
    throw err;
  }
  const text = await res.text();
  return (text ? JSON.parse(text) : null) as T;
}

export const get = <T>(path: string, query?: RequestOptions['query'], signal?: AbortSignal) =>
  request<T>('GET', path, { query, signal });
export const post = <T>(path: string, body?: unknown, opts: RequestOptions = {}) =>
  request<T>('POST', path, { ...opts, body });
export const del = (path: string) => request<null>('DELETE', path);

/** A message for any thrown value. */
export function messageOf(e: unknown): string {
  if (e instanceof ApiError) {
    if (e.status === 401) return `Not authorised (401): set a valid API token in Settings. ${e.detail}`;
    if (e.status === 403) return `Forbidden (403): this API token may not do that. ${e.detail}`;
    return e.detail || e.title;
  }
  return (e as Error)?.message ?? String(e);
}
