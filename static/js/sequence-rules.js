// The rules a demonstrated sequence must follow, as the server applies them (after holds are
// collapsed, app/model/learning.py `observations`), so the Record page can say so while the
// operator builds it instead of after a refused submission.

/**
 * Given a sequence of grasp ids without consecutive repeats and the horizon D, return what
 * the server would refuse in it, in the operator's words; null when it is acceptable or not
 * finished yet (fewer than 2 grasps).
 */
export function sequenceProblem(sequence, horizon) {
  if (sequence.length < 2) return null;
  if (sequence.length > horizon + 1) {
    return `${sequence.length} grasps are too many: a demonstration has at most ${horizon + 1} `
      + `(the horizon D = ${horizon} transitions). Undo the extra ones.`;
  }
  const goal = sequence[sequence.length - 1];
  if (sequence[0] === goal) {
    return `It ends where it starts (${goal}): a demonstration moves to a different grasp.`;
  }
  const first = sequence.indexOf(goal);
  if (first < sequence.length - 1) {
    return `It reaches its last grasp ${goal} already at step ${first + 1}: a demonstration ends `
      + `at its first arrival at the goal. Undo back to step ${first + 1}.`;
  }
  return null;
}
