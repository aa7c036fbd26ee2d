// The Record page's skip dialog: skip the query with a reason (stored for the subject, listed on
// the Data page) or without one (just the next query).

import { api, ApiError } from "./api.js";
import { RECORD_REASON } from "./record-lease.js";
import { skipReasonText } from "./skip-reasons.js";
import { clearErrors, el, graspLabel, showError } from "./ui.js";

/**
 * Bind the skip button and its dialog. `query()` is the query shown, `subject` the record form's
 * subject field, `objectName(id)` names an object; `skipped(subjectGiven)` moves on to the next
 * query once a skip is stored or asked without a reason, and `result` says what was stored.
 */
export function bindSkipDialog({ catalog, query, subject, objectName, result, skipped }) {
  const dialog = document.querySelector("#skip-dialog");
  const skipForm = document.querySelector("#skip-form");

  function open() {
    const shown = query();
    if (!shown) return skipped("");
    document.querySelector("#skip-what").textContent = `${graspLabel(catalog.grasp(shown.start))}`
      + ` → ${graspLabel(catalog.grasp(shown.goal))} with the ${objectName(shown.object).toLowerCase()}.`;
    clearErrors(skipForm);
    // The subject can be given here: a reason is stored for a subject.
    skipForm.subject.value = subject.value.trim();
    dialog.showModal();
    return null;
  }

  async function submit(event) {
    event.preventDefault();
    clearErrors(skipForm);
    const reason = skipForm.reason.value;
    const shown = query();
    if (!reason) {
      dialog.close();
      await skipped("");
      return;
    }
    const body = { object: shown.object, start: shown.start, goal: shown.goal, reason,
      subject: skipForm.subject.value.trim(), notes: skipForm.notes.value.trim() };
    if (reason !== "other" && !body.subject) {
      showError(skipForm, new ApiError(422, [{ loc: ["body", "subject"], msg: "Enter the "
        + "subject: this reason is stored for the subject." }]));
      return;
    }
    if (reason === "other" && !body.notes) {
      showError(skipForm, new ApiError(422, [{ loc: [], msg: "Say what happened beside Other." }]));
      skipForm.notes.focus();
      return;
    }
    try {
      const stored = await api.post("/queries/skips", body, { askReason: RECORD_REASON });
      dialog.close();
      skipForm.reset();
      result.replaceChildren(el("p", {}, el("strong", {}, `Skipped ${shown.start} → ${shown.goal}`),
        ` (${objectName(shown.object)})${body.subject ? ` for ${body.subject}` : ""}: `
        + `${skipReasonText(reason)}${body.notes ? ` (${body.notes})` : ""}. Stored as skip #${stored.id}; `
        + "the Data page lists it."));
      result.dataset.skip = stored.id;
      await skipped(body.subject);
    } catch (error) {
      showError(skipForm, error);
    }
  }

  document.querySelector("#skip-query").addEventListener("click", open);
  skipForm.addEventListener("submit", submit);
  skipForm.querySelector(".cancel").addEventListener("click", () => dialog.close());
  skipForm.notes.addEventListener("input", () => {
    if (skipForm.notes.value) skipForm.reason.value = "other";
  });
}
