// This browser session's recordings, kept in sessionStorage (one tab, until it is closed):
// what the Record page counts against the lab's target per subject, and what its "Undo last
// recording" retracts. The subject last recorded is kept too, so a reload says it carried over.

const RECORDINGS_KEY = "inhand.session.recordings";
const SUBJECT_KEY = "inhand.session.subject";

/** [{id, object, sequence, subject, at, retracted}] in the order recorded. */
export function sessionRecordings() {
  try {
    return JSON.parse(sessionStorage.getItem(RECORDINGS_KEY) || "[]");
  } catch {
    return []; // unreadable: start the session again
  }
}

function save(recordings) {
  sessionStorage.setItem(RECORDINGS_KEY, JSON.stringify(recordings));
}

/** Keep a submission of this session (and its subject as the last one). */
export function rememberRecording({ id, object, sequence, subject }) {
  save([...sessionRecordings(), { id, object, sequence, subject, at: new Date().toISOString(),
    retracted: false }]);
  sessionStorage.setItem(SUBJECT_KEY, subject);
}

/** Mark a recording of this session retracted. */
export function markRetracted(id) {
  save(sessionRecordings().map((r) => (r.id === id ? { ...r, retracted: true } : r)));
}

/** The last recording of this session that still counts, or null. */
export function lastStanding() {
  return sessionRecordings().filter((r) => !r.retracted).pop() ?? null;
}

/** Standing recordings of this session per subject, in the order subjects first recorded. */
export function perSubject() {
  const counts = new Map();
  for (const r of sessionRecordings()) {
    if (!r.retracted) counts.set(r.subject, (counts.get(r.subject) ?? 0) + 1);
  }
  return counts;
}

/** The subject this session recorded last, or "". */
export function lastSubject() {
  return sessionStorage.getItem(SUBJECT_KEY) ?? "";
}
