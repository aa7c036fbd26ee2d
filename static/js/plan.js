// Plan: the k best grasp sequences for a start, goal and object under the initial or the
// learned policy, each playable on the hand.

import { api } from "./api.js";
import { graspOptions, loadCatalog, objectOptions } from "./catalog.js";
import {
  clearErrors, el, format, graspLabel, initPage, sequenceSteps, showError,
} from "./ui.js";
import { HandView, viewCaption } from "./viewer.js";

const form = document.querySelector("#plan-form");
const plans = document.querySelector("#plans");
let catalog;
let hand;

function chosen() {
  return {
    start: form.start.value, goal: form.goal.value, object: form.object.value,
    policy: form.policy.value, order: form.order.value, k: form.k.value,
  };
}

async function plan(event) {
  event?.preventDefault();
  clearErrors(form);
  const query = chosen();
  history.replaceState(null, "", `?${new URLSearchParams(query)}${location.hash}`);
  try {
    const answer = await api.get("/plan", query);
    render(answer);
    hand.show(answer.start, answer.object); // the scene follows the plan shown
    if (event) reveal(plans.closest("section"));
  } catch (error) {
    showError(form, error);
  }
}

/** Scroll the answer into view when its first sequences are below the fold (a laptop screen
 * after Plan shows only the form): the answer is what the operator asked for. */
function reveal(section) {
  const firstRow = section.querySelector("tbody tr") ?? section;
  if (firstRow.getBoundingClientRect().bottom <= window.innerHeight) return;
  const still = window.matchMedia("(prefers-reduced-motion: reduce)").matches;
  section.scrollIntoView({ block: "start", behavior: still ? "auto" : "smooth" });
}

// Why the first sequence of each order is first, in the operator's words.
const ORDER_REASONS = {
  policy: "First: the sequence the policy itself generates (II-D): at each step its most probable "
    + "next grasp that repeats none and can still reach the goal in time. Then the sequences that "
    + "stray least from its choices (choice score: the product of q(step) / max q at each step).",
  success: "By probability of success: the product of p along the sequence (eq. 13), among the "
    + "moves the policy makes.",
  likelihood: "By policy probability: the product of q along the sequence, how probable it is "
    + "that a human performs it.",
};

function render(answer) {
  if (!answer.sequences.length) {
    const object = catalog.object(answer.object);
    plans.replaceChildren(el("p", { class: "no-plan" }, `No sequence reaches ${answer.goal} from `
      + `${answer.start} with the ${object.name.toLowerCase()}: ${answer.reason}.`));
    return;
  }
  // Play first and short headings (their long form in the title): the table fits the form's
  // column beside the 3D view on a 1024px screen.
  const rows = answer.sequences.map((sequence, index) => el("tr", {},
    el("td", { class: "play-cell" }, el("button", {
      type: "button", dataset: { play: index },
      "aria-label": `Play sequence ${index + 1} on the hand`,
      onclick: () => hand.play(sequence.grasps, answer.object),
    }, `▶ ${index + 1}`)),
    el("td", {}, sequenceSteps(sequence.grasps, catalog.grasp),
      el("div", { class: "muted" }, sequence.grasps.map((id) => catalog.grasp(id).name).join(" → "))),
    el("td", { class: "number" }, format.probability(sequence.success_probability)),
    el("td", { class: "number" }, format.probability(sequence.policy_probability)),
    el("td", { class: "number" }, format.probability(sequence.choice_score))));
  plans.replaceChildren(
    el("p", { class: "hint" }, `${answer.policy} policy, ${catalog.object(answer.object).name}, `
      + `${graspLabel(catalog.grasp(answer.start))} → ${graspLabel(catalog.grasp(answer.goal))}`),
    el("p", { id: "order-reason" }, ORDER_REASONS[answer.order]),
    el("div", { class: "table-wrap" }, el("table", { id: "plan-table" },
      el("thead", {}, el("tr", {}, el("th", {}, "#"), el("th", {}, "Grasps"),
        el("th", { class: "number", title: "success probability: the product of p along the "
          + "sequence (eq. 13)" }, "Success"),
        el("th", { class: "number", title: "policy probability: the product of the policy's q "
          + "along the sequence" }, "Policy"),
        el("th", { class: "number", title: "choice score: the product over the steps of "
          + "q(step) / max q, 1 when every step is the policy's first choice" }, "Choice"))),
      el("tbody", {}, rows))));
}

async function main() {
  initPage();
  hand = new HandView(document.querySelector("#hand"), {
    caption: (status) => (catalog ? viewCaption(status, catalog) : ""),
  });
  catalog = await loadCatalog();
  graspOptions(form.start, catalog.grasps);
  graspOptions(form.goal, catalog.grasps);
  objectOptions(form.object, catalog.objects);
  const given = new URLSearchParams(location.search);
  form.start.value = given.get("start") || "11";
  form.goal.value = given.get("goal") || "26";
  form.object.value = given.get("object") || "ball";
  if (given.get("policy")) form.policy.value = given.get("policy");
  if (given.get("order")) form.order.value = given.get("order");
  if (given.get("k")) form.k.value = given.get("k");
  form.addEventListener("submit", plan);
  await hand.start();
  hand.show(Number(form.start.value), form.object.value);
  // The scene follows the form: the start (or the goal just chosen) with the chosen object.
  for (const field of [form.start, form.object]) {
    field.addEventListener("change", () => hand.show(Number(form.start.value), form.object.value));
  }
  form.goal.addEventListener("change", () => hand.show(Number(form.goal.value), form.object.value));
  if (given.has("start")) await plan();
  hand.embed(); // the form and the plan are on screen: now the 3D view may start
}

main();
