// The Record page's sequence editor: the grasps entered so far as chips, the note that says what
// the sequence still lacks (or why Record will ask), and the editor's buttons enabled to match.

import { thumbnailUrl } from "./catalog.js";
import { sequenceProblem } from "./sequence-rules.js";
import { clearFieldError, el, graspLabel } from "./ui.js";

const READY = "Ready to record.";

/** Scroll the form column so a message shows whole above the sticky Record bar: the column's
 * scroll padding is the bar's height, however many rows its buttons wrap to. */
export function revealMessage(message) {
  requestAnimationFrame(() => {
    const column = message.closest(".record-column");
    const bar = document.querySelector(".sequence-card .actions");
    if (column && bar) column.style.scrollPaddingBottom = `${bar.offsetHeight + 8}px`;
    message.scrollIntoView({ block: "nearest" });
  });
}

/** What the operator should do next with `sequence` for `query` (READY when nothing). */
function sequenceAdvice(sequence, query, ruledOut) {
  if (!query) return "";
  if (!sequence.length) return `Begin with the start grasp ${query.start}.`;
  const last = sequence[sequence.length - 1];
  if (sequence[0] !== query.start) {
    return `This sequence starts at ${sequence[0]}, not at the query's ${query.start}: Record `
      + "asks before storing it.";
  }
  if (sequence.length === 1) return `Add the grasps the subject goes through, up to the goal ${query.goal}.`;
  if (last !== query.goal) {
    return `It ends at ${last}, not at the query's goal ${query.goal}: Record asks before `
      + "storing it.";
  }
  const novel = sequence.filter((id) => ruledOut.includes(id));
  if (novel.length) {
    return `${novel.join(", ")} ${novel.length === 1 ? "is" : "are"} ruled out for this object: `
      + "Record asks before storing it as novel.";
  }
  return READY;
}

/**
 * Show `sequence` (grasp ids) in the record form: chips marked start, goal and ruled out (the
 * grasps in `ruledOut` for the object), the glove's marks, and the note under them.
 */
export function renderSequence(form, { sequence, query, horizon, catalog, ruledOut, glove }) {
  const list = form.querySelector("#sequence");
  const note = form.querySelector("#sequence-note");
  list.replaceChildren(...sequence.map((id, index) => {
    const grasp = catalog.grasp(id);
    const marks = [];
    if (index === 0 && query && id === query.start) marks.push("start");
    if (index === sequence.length - 1 && query && id === query.goal && index > 0) marks.push("goal");
    if (ruledOut.includes(id)) marks.push("ruled out");
    const chip = el("li", { class: `chip ${marks.join(" ").replace("ruled out", "ruled-out")}`,
      dataset: { grasp: id }, title: ruledOut.includes(id)
        ? `${graspLabel(grasp)} is not expected with this object: recorded as novel` : null },
      el("img", { src: thumbnailUrl(id), alt: "", width: 32, height: 32 }),
      el("span", {}, graspLabel(grasp)),
      marks.length ? el("span", { class: "mark" }, marks.join(", ")) : null);
    glove.decorate(chip, index, id);
    return chip;
  }));
  if (!sequence.length) list.append(el("li", { class: "empty" }, "No grasp yet."));
  // An error the server gave for an earlier sequence no longer applies.
  clearFieldError(form, "sequence");
  form.querySelector(".form-error").hidden = true;
  const problem = sequenceProblem(sequence, horizon);
  note.textContent = problem ?? sequenceAdvice(sequence, query, ruledOut);
  if (problem) revealMessage(note);
  note.classList.toggle("problem", Boolean(problem));
  note.dataset.ready = String(!problem && note.textContent === READY);
  form.querySelector("#undo").disabled = !sequence.length;
  form.querySelector("#clear").disabled = sequence.length <= (query ? 1 : 0);
  form.querySelector("#play-sequence").disabled = sequence.length < 2;
}
