// Record from a data glove: a recording (CSV t,<joint>,... or the JSON body of
// POST /api/v1/recognitions) becomes the proposed sequence; each proposed grasp shows how sure
// the recognition is and its alternatives, and one click swaps a grasp for an alternative.
// The stream's id goes with the demonstration, so the record names the recording it came from.

import { api } from "./api.js";
import { el } from "./ui.js";

const SHOWN_ALTERNATIVES = 3;

function percent(score) {
  return score >= 0.995 ? ">99 %" : score < 0.01 ? "<1 %" : `${Math.round(score * 100)} %`;
}

function contentType(file) {
  return file.name.toLowerCase().endsWith(".json") || file.type === "application/json"
    ? "application/json" : "text/csv";
}

/** The proposal of one recording: its stream id and, per grasp of the sequence, the options
 * [{grasp, score}] (the proposed grasp first), its time span and whether the object rules it out. */
export class GloveProposal {
  constructor(input, status, { catalog, context, onPropose, onSwap }) {
    Object.assign(this, { input, status, catalog, context, onPropose, onSwap });
    this.forget();
    input.addEventListener("change", () => {
      if (input.files.length) this.propose(input.files[0]);
    });
  }

  /** Recognise a recording and hand its sequence, if it has one, to the page. */
  async propose(file) {
    this.forget({ keepFile: true });
    this.say(`Recognising ${file.name}…`, "working");
    const { object, subject } = this.context();
    try {
      const found = await api.upload("/recognitions", file, contentType(file),
        { object, subject: subject || undefined });
      if (!found.sequence.length) {  // nothing to propose: the sequence stays as it is
        this.say(`${file.name}: ${found.reason}.`, "failed");
        return;
      }
      this.streamId = found.stream_id;
      this.segments = found.segments.map((s) => ({
        options: [{ grasp: s.grasp, score: s.confidence }, ...s.alternatives],
        span: `${s.start_s.toFixed(2)}–${s.end_s.toFixed(2)} s`,
        ruledOut: s.ruled_out,
      }));
      this.say(this.summary(file, found), "proposed");
      this.onPropose(found.sequence);
    } catch (error) {
      this.say(`${file.name}: ${error.message}`, "failed");
    }
  }

  summary(file, found) {
    const templates = found.templates === "subject" ? "the subject's calibration"
      : "the stored postures";
    const missing = found.joints.missing.length
      ? `; no ${found.joints.missing.join(", ")} in the recording` : "";
    return `Proposed from ${file.name}: ${found.sequence.length} grasp(s) in ${found.frames} `
      + `frames over ${found.duration_s.toFixed(1)} s (noise ≈${found.noise_deg.toFixed(1)}°, `
      + `${templates}${missing}). Check each grasp; click an alternative to swap it.`;
  }

  /** Show what the proposal is doing; `state` (working, proposed, failed or empty) is also
   * the status element's data-state. */
  say(text, state = "") {
    this.status.textContent = text;
    this.status.dataset.state = state;
    this.status.classList.toggle("field-error", state === "failed");
  }

  /** Drop the proposal (the sequence was cleared, recorded or replaced by a new query). */
  forget({ keepFile = false } = {}) {
    this.streamId = null;
    this.segments = [];
    if (!keepFile) {
      this.input.value = "";
      this.say("");
    }
  }

  /** Keep the proposal for the first `length` grasps only (after an undo). */
  truncate(length) {
    this.segments.length = Math.min(this.segments.length, length);
  }

  /** Add the confidence and the alternatives of the grasp at `index`, shown as `grasp`, to
   * its chip in the observed-sequence strip. */
  decorate(chip, index, grasp) {
    const segment = this.segments[index];
    if (!segment) return;
    const shown = segment.options.find((o) => o.grasp === grasp);
    const others = segment.options.filter((o) => o.grasp !== grasp).slice(0, SHOWN_ALTERNATIVES);
    chip.classList.add("proposed");
    chip.classList.toggle("ruled-out", segment.ruledOut && grasp === segment.options[0].grasp);
    chip.title = `held ${segment.span}` + (segment.ruledOut
      ? "; the object rules this grasp out, the recording shows it" : "");
    chip.append(
      el("span", { class: "confidence", title: "how probable the recognition finds it" },
        shown ? percent(shown.score) : "chosen"),
      el("span", { class: "alternatives", role: "group", "aria-label": `Alternatives to step ${index + 1}` },
        ...others.map((option) => {
          const name = this.catalog.grasp(option.grasp)?.name ?? "";
          return el("button", {
            type: "button", class: "alternative", dataset: { grasp: option.grasp },
            title: `Swap for ${option.grasp} ${name} (${percent(option.score)})`,
            "aria-label": `Swap step ${index + 1} for ${option.grasp} ${name}, ${percent(option.score)}`,
            onclick: () => this.onSwap(index, option.grasp),
          }, `${option.grasp}`);
        })));
  }
}
