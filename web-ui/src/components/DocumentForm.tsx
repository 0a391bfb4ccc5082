// A whole RegionSpec, SearchSpec or DesignSpec pasted as JSON (or loaded from the paper's examples) and sent as it is:
// the server's field errors are shown at their place in the pasted document (line, column, the line itself)
// and can be selected in it.

import type { ComponentType } from 'preact';
import { useLocation } from 'preact-iso';
import { useRef, useState } from 'preact/hooks';
import { ApiError, messageOf, request } from '../api';
import { EXAMPLES, exampleBody, exampleByFile, type DocKind } from '../examples';
import { JsonSyntaxError, lineCol, locate, parseLocated, type Span } from '../jsonloc';
import type { FieldError } from '../types';
import { useId } from './form';

interface Located {
  error: FieldError;
  span: Span | null;
  exact: boolean;
  /** The pointer found: the error's own, or its nearest ancestor in the document. */
  at: string;
  line: number;
  col: number;
  text: string;
}

function lineOf(text: string, line: number): string {
  return text.split('\n')[line - 1] ?? '';
}

/** Each field error with where its pointer lies in `text`. */
function locateErrors(text: string, errors: FieldError[]): Located[] {
  let spans: Map<string, Span> | null = null;
  try {
    spans = parseLocated(text).spans;
  } catch {
    spans = null;
  }
  return errors.map((error) => {
    const found = spans ? locate(spans, error.pointer) : null;
    const span = found ? found.span : null;
    const pos = span ? (found!.exact && span.key ? span.key[0] : span.start) : 0;
    const { line, col } = lineCol(text, pos);
    return { error, span, exact: !!found?.exact, at: found?.at ?? '', line, col, text: lineOf(text, line) };
  });
}

/** What the form says of each kind of job document. */
const DOC_TEXT = {
  RegionSpec: {
    job: 'region job',
    launched: 'launched as region jobs',
    format: 'region',
    elsewhere: 'Figs. 4 and 7 are Scenarios, one grasp each: their hands’ regions are Table I (d) and Fig. 11.',
    placeholder: '{"name": "…", "object": {…}, "fingers": {…}, "motion": {…}, "grid": {…}}',
    refs: 'object_id, hand_id, ra_id',
  },
  SearchSpec: {
    job: 'search',
    launched: 'launched as searches',
    format: 'search',
    elsewhere: 'RegionSpecs (Table I, Fig. 11) are on the Regions page.',
    placeholder: '{"name": "…", "object": {…}, "fingers": {…}, "motion": {…}, "ra": {…}, "grid_step": …, "space": {…}}',
    refs: 'object_id, hand_id, ra_id, space_id',
  },
  DesignSpec: {
    job: 'design',
    launched: 'launched as designs',
    format: 'design',
    elsewhere: 'A design searches every candidate hand for each part: the parts are SearchSpecs without the hand.',
    placeholder: '{"name": "…", "parts": [{"name": "…", "object": {…}, "ra": {…}, "weight": 1}], "hands": {"kind": "chuck", "fingers": […], "finger_radius": […]}, "space": {…}, "grid_step": …}',
    refs: 'each part’s object_id, ra_id, space_id; the shared space_id',
  },
} as const;

export function DocumentForm({
  kind,
  path,
  submitLabel,
  onCreated,
}: {
  kind: Extract<DocKind, 'RegionSpec' | 'SearchSpec' | 'DesignSpec'>;
  path: string;
  submitLabel: string;
  onCreated: (id: string) => void;
}) {
  const [text, setText] = useState('');
  const [example, setExample] = useState('');
  const [busy, setBusy] = useState(false);
  const [problem, setProblem] = useState<ApiError | null>(null);
  const [syntax, setSyntax] = useState<{ message: string; line: number; col: number; text: string } | null>(null);
  const [located, setLocated] = useState<Located[]>([]);
  const area = useRef<HTMLTextAreaElement>(null);
  const id = useId('doc');
  const chosen = exampleByFile(example);
  const own = EXAMPLES.filter((e) => e.kind === kind);
  const others = EXAMPLES.filter((e) => e.kind !== kind);

  const clearErrors = () => {
    setProblem(null);
    setSyntax(null);
    setLocated([]);
  };
  const load = (file: string) => {
    setExample(file);
    const e = exampleByFile(file);
    if (e && e.kind === kind) {
      setText(exampleBody(e));
      clearErrors();
    }
  };
  const select = (span: Span | null, exact: boolean) => {
    const el = area.current;
    if (!el || !span) return;
    el.focus();
    if (exact && span.key) el.setSelectionRange(span.key[0], span.end);
    else el.setSelectionRange(span.start, span.end);
  };
  const submit = async (ev: Event) => {
    ev.preventDefault();
    clearErrors();
    try {
      parseLocated(text);
    } catch (e) {
      if (e instanceof JsonSyntaxError) {
        const { line, col } = lineCol(text, e.pos);
        setSyntax({ message: e.message, line, col, text: lineOf(text, line) });
        area.current?.focus();
        area.current?.setSelectionRange(e.pos, Math.min(text.length, e.pos + 1));
        return;
      }
      throw e;
    }
    setBusy(true);
    try {
      // The text itself: the server is strict (a key given twice, an unknown field) where JSON.parse is not.
      const res = await request<{ id: string }>('POST', path, { raw: { data: text, contentType: 'application/json' } });
      onCreated(res.id);
    } catch (e) {
      if (e instanceof ApiError) {
        setProblem(e);
        setLocated(locateErrors(text, e.errors));
      } else {
        setProblem(new ApiError({ title: 'Error', status: 0, detail: messageOf(e) }));
      }
    } finally {
      setBusy(false);
    }
  };
  const invalid = !!syntax || located.length > 0;
  return (
    <form class="form doc-form" aria-label={`New ${DOC_TEXT[kind].job} from a JSON document`} onSubmit={submit} noValidate>
      <div class="field">
        <label for={`${id}-example`}>Load a paper example</label>
        <select id={`${id}-example`} value={example} onChange={(e) => load(e.currentTarget.value)}>
          <option value="">choose an example…</option>
          <optgroup label={`${kind}s: ${DOC_TEXT[kind].launched}`}>
            {own.map((e) => (
              <option key={e.file} value={e.file}>
                {e.title} — {e.kind} ({e.file})
              </option>
            ))}
          </optgroup>
          <optgroup label="Other kinds (not for this form)">
            {others.map((e) => (
              <option key={e.file} value={e.file} disabled>
                {e.title} — {e.kind === 'Scenario' ? 'a Scenario (one grasp)' : `a ${e.kind}`} ({e.file})
              </option>
            ))}
          </optgroup>
        </select>
        <small class="hint example-about" aria-live="polite">
          {chosen ? (
            <>
              <strong>{chosen.title}</strong>, a {chosen.kind}: {chosen.about}. Loaded below with a <code>name</code>: edit it or{' '}
              {submitLabel.toLowerCase()}.
            </>
          ) : (
            <>
              The paper's figures and tables ({own.length} {kind}s). {DOC_TEXT[kind].elsewhere}
            </>
          )}
        </small>
      </div>
      <div class={`field ${invalid ? 'has-error' : ''}`}>
        <label for={`${id}-text`}>{kind} JSON document</label>
        <textarea
          id={`${id}-text`}
          ref={area}
          class="doc-text"
          rows={16}
          spellcheck={false}
          autoComplete="off"
          placeholder={DOC_TEXT[kind].placeholder}
          value={text}
          onInput={(e) => {
            setText(e.currentTarget.value);
            setSyntax(null);
          }}
          {...(invalid ? { 'aria-invalid': 'true' as const, 'aria-describedby': `${id}-errors` } : {})}
        />
        <small class="hint">
          The API's own document (docs/formats/{DOC_TEXT[kind].format}.md), in SI units (m, rad, s) whatever
          the unit choice; <code>name</code> names the job, and stored specifications may be named by id (
          <code>{DOC_TEXT[kind].refs}</code>).
        </small>
      </div>
      <div class="form-actions">
        <button type="submit" disabled={busy || !text.trim()}>
          {busy ? 'Sending…' : submitLabel}
        </button>
        <button
          type="button"
          class="secondary"
          disabled={!text.trim()}
          onClick={() => {
            try {
              setText(JSON.stringify(parseLocated(text).value, null, 2));
              setSyntax(null);
            } catch {
              // Left as it is: Launch reports where it breaks.
            }
          }}
        >
          Format
        </button>
      </div>
      {syntax && (
        <div class="form-error doc-errors" id={`${id}-errors`} role="alert">
          <strong>Not JSON</strong>
          <p class="doc-error">
            Line {syntax.line}, column {syntax.col}: {syntax.message}
          </p>
          <pre class="doc-snippet">
            {syntax.line} | {syntax.text}
          </pre>
        </div>
      )}
      {problem && (
        <div class="form-error doc-errors" id={`${id}-errors`} role="alert">
          <strong>
            {problem.title} ({problem.status})
          </strong>
          {located.length === 0 ? (
            <p>{messageOf(problem)}</p>
          ) : (
            <ul>
              {located.map((l) => (
                <li key={l.error.pointer + l.error.message} class="doc-error" data-pointer={l.error.pointer}>
                  <code>{l.error.pointer || '/'}</code>{' '}
                  {l.span &&
                    (l.exact ? (
                      <span class="doc-where">
                        at line {l.line}, column {l.col}
                      </span>
                    ) : (
                      <span class="doc-where">
                        (not in the document; {l.at ? <code>{l.at}</code> : 'the document'} is at line {l.line}, column {l.col})
                      </span>
                    ))}
                  : {l.error.message}
                  {l.span && (
                    <>
                      <pre class="doc-snippet">
                        {l.line} | {l.text}
                      </pre>
                      <button type="button" class="secondary small" onClick={() => select(l.span, l.exact)}>
                        Select in the document
                      </button>
                    </>
                  )}
                </li>
              ))}
            </ul>
          )}
        </div>
      )}
    </form>
  );
}

/** The two ways to start a job: the form over stored specifications, or a pasted document. */
export function ModeTabs({
  mode,
  onMode,
  label,
}: {
  mode: 'form' | 'document';
  onMode: (m: 'form' | 'document') => void;
  label: string;
}) {
  const modes = [
    { key: 'form', label: 'Stored specifications' },
    { key: 'document', label: 'JSON document or paper example' },
  ] as const;
  return (
    <div role="tablist" aria-label={label} class="tabs mode-tabs">
      {modes.map((m) => (
        <button
          key={m.key}
          role="tab"
          type="button"
          aria-selected={mode === m.key}
          tabIndex={mode === m.key ? 0 : -1}
          onClick={() => onMode(m.key)}
          onKeyDown={(e) => {
            if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
              e.preventDefault();
              onMode(mode === 'form' ? 'document' : 'form');
            }
          }}
        >
          {m.label}
        </button>
      ))}
    </div>
  );
}

/** The document each collection of jobs is started with. */
const JOB_DOCUMENTS = { regions: 'RegionSpec', searches: 'SearchSpec', designs: 'DesignSpec' } as const;

/**
 * The card that starts a job: its form over stored specifications or a pasted document, with the tabs
 * between them; the job started is opened.
 */
export function LaunchCard({
  kind,
  label,
  submitLabel,
  form: JobForm,
}: {
  /** The collection: `/api/{kind}` in the API, `/{kind}/{id}` a job's page. */
  kind: keyof typeof JOB_DOCUMENTS;
  /** Names the tabs. */
  label: string;
  submitLabel: string;
  form: ComponentType<{ onCreated: (id: string) => void }>;
}) {
  const { route } = useLocation();
  const [mode, setMode] = useState<'form' | 'document'>('form');
  const created = (id: string) => route(`/${kind}/${id}`);
  return (
    <section class="card">
      <ModeTabs mode={mode} onMode={setMode} label={label} />
      {mode === 'form' ? (
        <JobForm onCreated={created} />
      ) : (
        <DocumentForm kind={JOB_DOCUMENTS[kind]} path={`/api/${kind}`} submitLabel={submitLabel} onCreated={created} />
      )}
    </section>
  );
}
