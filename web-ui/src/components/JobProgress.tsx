// A live job's state: status, progress (done/total), simulations and their rate, the best strategy so
// far (searches) and a cancel button; region, search and calibration jobs alike.

import { useState } from 'preact/hooks';
import { messageOf, post } from '../api';
import type { JobFields } from '../types';
import { StatusBadge, fmt, paramsText } from './common';
import { useUnits } from '../units';

export function JobProgress({
  kind,
  job,
  perSecond,
  onChanged,
  unit,
}: {
  kind: 'regions' | 'searches' | 'calibrations' | 'designs';
  job: JobFields;
  perSecond: number | null;
  onChanged: () => void;
  unit: string;
}) {
  const { id, status, progress, error, started_at: startedAt, finished_at: finishedAt } = job;
  useUnits();
  const [cancelError, setCancelError] = useState<string | null>(null);
  const [busy, setBusy] = useState(false);
  const live = status === 'queued' || status === 'running';
  const cancel = async () => {
    setBusy(true);
    try {
      await post(`/api/${kind}/${id}/cancel`);
      setCancelError(null);
    } catch (e) {
      setCancelError(messageOf(e));
    } finally {
      setBusy(false);
      onChanged();
    }
  };
  const total = Math.max(progress.total, 0);
  // An ended job: its average rate from first start to end (includes any time spent queued again).
  const seconds =
    !live && startedAt && finishedAt ? (new Date(finishedAt).getTime() - new Date(startedAt).getTime()) / 1000 : NaN;
  const average = seconds > 0 ? progress.simulations / seconds : null;
  return (
    <div class="job-progress" aria-live="polite">
      <dl class="facts">
        <div>
          <dt>Status</dt>
          <dd>
            <StatusBadge status={status} />
          </dd>
        </div>
        <div>
          <dt>Progress</dt>
          <dd>
            <span class="progress-text">
              {progress.done} / {total} {unit}
            </span>
          </dd>
        </div>
        <div>
          <dt>Simulations</dt>
          <dd>{progress.simulations.toLocaleString()}</dd>
        </div>
        <div>
          <dt>Simulations per second{live ? '' : ' (average)'}</dt>
          <dd class="rate">
            {live
              ? perSecond === null
                ? '—'
                : Math.round(perSecond).toLocaleString()
              : average === null
                ? '—'
                : Math.round(average).toLocaleString()}
          </dd>
        </div>
        {progress.best?.params && (
          <div class="wide">
            <dt>Best strategy so far</dt>
            <dd class="best">
              {paramsText(progress.best.params)}; T = {fmt(progress.best.time)} s
            </dd>
          </div>
        )}
      </dl>
      <progress
        max={total || 1}
        value={status === 'completed' ? total || 1 : progress.done}
        aria-label={`Progress of ${kind === 'regions' ? 'the region job' : kind === 'searches' ? 'the search' : kind === 'designs' ? 'the design' : 'the calibration'}`}
      />
      {error && (
        <p class="error-note" role="alert">
          Failed: {error}
        </p>
      )}
      {live && (
        <button type="button" class="danger" onClick={cancel} disabled={busy}>
          {busy ? 'Cancelling…' : 'Cancel job'}
        </button>
      )}
      {cancelError && (
        <p class="error-note" role="alert">
          {cancelError}
        </p>
      )}
    </div>
  );
}
