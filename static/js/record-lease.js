// The lease of the Record page's query: claim the next query for this station (the queue hands
// a leased query to no other station), else read the ranking; give a held query back.

import { api, ApiError, storedToken } from "./api.js";

export const RECORD_REASON = "This station needs an operator token to record demonstrations and to "
  + "hold its queries.";

/** Whether two queries are the same object, start and goal. */
export function sameQuery(a, b) {
  return a && b && a.object === b.object && a.start === b.start && a.goal === b.goal;
}

/** Give a held query back to the queue (`keepalive` lets it outlive a closing page). */
export function releaseQuery(query, keepalive = false) {
  return api.delete(`/queries/claims/${query.object}/${query.start}/${query.goal}`, { keepalive })
    .catch(() => null); // expired already: nothing to give back
}

/** The next query for `object` (null: any), leased when the token allows it, else the top of
 * the ranking, or the one after `skipPast`: {query, claimed, expires, leaseProblem}. */
export async function nextLease(object, { skipPast = null } = {}) {
  const lease = { query: null, claimed: false, expires: null,
    leaseProblem: "this station has no token yet" };
  if (storedToken()) {
    try {
      const claim = await api.post("/queries/claim", { object }, { askReason: RECORD_REASON });
      Object.assign(lease, { query: claim.query, claimed: true, expires: claim.expires_at,
        leaseProblem: null });
    } catch (error) {
      if (!(error instanceof ApiError) || ![401, 403].includes(error.status)) throw error;
      lease.leaseProblem = error.message;
    }
  }
  if (!lease.query) {
    const ranked = await api.get("/queries", { object, limit: skipPast ? 50 : 1 });
    const index = skipPast ? ranked.findIndex((q) => sameQuery(q, skipPast)) + 1 : 0;
    lease.query = ranked[index % Math.max(ranked.length, 1)] ?? null;
  }
  return lease;
}
