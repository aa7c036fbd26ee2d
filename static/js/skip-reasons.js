// Why a query was skipped, in the operator's words: the API's reason codes (POST
// /queries/skips) as the Record page's message and the Data page's skip table say them.

export const SKIP_REASONS = {
  could_not_do_it: "could not do it",
  dropped_object: "dropped the object",
  other: "other",
};

/** The reason as a sentence about the subject ("the subject could not do it"; "other"). */
export function skipReasonText(reason) {
  return reason === "other" ? SKIP_REASONS.other : `the subject ${SKIP_REASONS[reason] ?? reason}`;
}
