// A JSON parser that remembers where each value lies in the text, so that the server's field errors
// (RFC 6901 pointers, docs/formats/errors.md) can be shown at their place in a pasted document.

export interface Span {
  /** Offsets of the value in the text: [start, end). */
  start: number;
  end: number;
  /** The offsets of its key, for a member of an object. */
  key?: [number, number];
}

export class JsonSyntaxError extends Error {
  pos: number;
  constructor(message: string, pos: number) {
    super(message);
    this.pos = pos;
  }
}

export interface Located {
  value: unknown;
  /** Every value by its JSON pointer ("" is the whole document). */
  spans: Map<string, Span>;
}

const escapeToken = (t: string) => t.replace(/~/g, '~0').replace(/\//g, '~1');

/** Parses `text` as JSON, recording the span of every value; throws JsonSyntaxError with an offset. */
export function parseLocated(text: string): Located {
  const spans = new Map<string, Span>();
  let i = 0;
  const ws = () => {
    while (i < text.length && ' \t\n\r'.includes(text[i])) i++;
  };
  const fail = (what: string): never => {
    throw new JsonSyntaxError(i >= text.length ? `unexpected end of the document: ${what}` : `${what}, found “${text[i]}”`, i);
  };
  const str = (): string => {
    const start = i;
    i++; // the opening quote
    let out = '';
    while (i < text.length && text[i] !== '"') {
      const c = text[i];
      if (c === '\\') {
        const e = text[i + 1];
        const simple: Record<string, string> = { '"': '"', '\\': '\\', '/': '/', b: '\b', f: '\f', n: '\n', r: '\r', t: '\t' };
        if (e in simple) {
          out += simple[e];
          i += 2;
        } else if (e === 'u' && /^[0-9a-fA-F]{4}$/.test(text.slice(i + 2, i + 6))) {
          out += String.fromCharCode(parseInt(text.slice(i + 2, i + 6), 16));
          i += 6;
        } else {
          i++;
          fail('a bad escape in a string');
        }
      } else if (c < ' ') {
        fail('a control character in a string');
      } else {
        out += c;
        i++;
      }
    }
    if (i >= text.length) {
      i = start;
      throw new JsonSyntaxError('a string is not closed', start);
    }
    i++;
    return out;
  };
  /** Reads the comma-separated entries of an object or a list, each with `entry`, from its opening bracket past `close`. */
  const entries = (close: '}' | ']', what: string, entry: () => void) => {
    i++;
    ws();
    if (text[i] === close) {
      i++;
      return;
    }
    for (;;) {
      entry();
      ws();
      if (text[i] === ',') {
        i++;
        continue;
      }
      if (text[i] === close) {
        i++;
        return;
      }
      fail(`expected “,” or “${close}” in ${what}`);
    }
  };
  const value = (pointer: string, key?: [number, number]): unknown => {
    ws();
    const start = i;
    let v: unknown;
    const c = text[i];
    if (c === '{') {
      const obj: Record<string, unknown> = {};
      entries('}', 'an object', () => {
        ws();
        if (text[i] !== '"') fail('expected a key in quotes');
        const ks = i;
        const k = str();
        const ke = i;
        ws();
        if (text[i] !== ':') fail('expected “:” after a key');
        i++;
        obj[k] = value(`${pointer}/${escapeToken(k)}`, [ks, ke]);
      });
      v = obj;
    } else if (c === '[') {
      const arr: unknown[] = [];
      entries(']', 'a list', () => arr.push(value(`${pointer}/${arr.length}`)));
      v = arr;
    } else if (c === '"') {
      v = str();
    } else {
      const m = /^(?:-?(?:0|[1-9]\d*)(?:\.\d+)?(?:[eE][-+]?\d+)?|true|false|null)/.exec(text.slice(i, i + 400));
      if (!m) fail('expected a value (an object, a list, a string, a number, true, false or null)');
      i += m![0].length;
      v = JSON.parse(m![0]);
    }
    spans.set(pointer, { start, end: i, key });
    return v;
  };
  const v = value('');
  ws();
  if (i < text.length) fail('trailing text after the document');
  return { value: v, spans };
}

/** The 1-based line and column of an offset. */
export function lineCol(text: string, pos: number): { line: number; col: number } {
  const before = text.slice(0, pos);
  const line = before.split('\n').length;
  return { line, col: pos - before.lastIndexOf('\n') };
}

/**
 * Where a pointer lies in a parsed document: its own span, or (for a field that is missing) the span of
 * its nearest ancestor that exists, with `exact` false.
 */
export function locate(spans: Map<string, Span>, pointer: string): { span: Span; exact: boolean; at: string } | null {
  let p = pointer;
  for (;;) {
    const s = spans.get(p);
    if (s) return { span: s, exact: p === pointer, at: p };
    if (p === '') return null;
    p = p.slice(0, p.lastIndexOf('/'));
  }
}
