// Progress: how learning moved the policy of one object. Fig. 8's histograms of H' before and
// after learning and of their difference, demonstrations per subject, the sequences whose best
// plan changed (Fig. 9), when to stop recording, where subjects disagree, and the grasp
// transition graph with its groups (Fig. 6), and the queries several subjects could not do.

import { api, ApiError } from "./api.js";
import { loadCatalog, objectOptions } from "./catalog.js";
import { barList, graphGroups, histogram, transitionGraph } from "./charts.js";
import { clearErrors, el, format, initPage, sequenceSteps, showError } from "./ui.js";

const form = document.querySelector("#progress-form");
const graphObject = document.querySelector("#graph-object");
let catalog;

async function entropy(object, bins) {
  const report = await api.get("/progress/entropy", { object, bins });
  const style = getComputedStyle(document.documentElement);
  const colour = (name) => style.getPropertyValue(name).trim();
  document.querySelector("#entropy-summary").textContent = `${report.parent_sets} parent sets `
    + `(start, goal) of the ${catalog.object(object).name.toLowerCase()} have a choice to learn; `
    + `${report.changed} changed through learning, ${report.increased} of them gained entropy `
    + "(Δ < 0: learning showed a move the expert estimate ruled out).";
  document.querySelector("#entropy-chart").replaceChildren(histogram({
    edges: report.initial.edges, xLabel: "normalised entropy H′ (eq. 19)",
    yLabel: "parent sets", title: "H′ before and after learning",
    series: [
      { label: "before learning", counts: report.initial.counts, colour: colour("--before") },
      { label: "after learning", counts: report.learned.counts, colour: colour("--after") },
    ],
  }));
  document.querySelector("#difference-chart").replaceChildren(report.changed
    ? histogram({
      edges: report.difference.edges, xLabel: "Δ = H′ before − H′ after",
      yLabel: "parent sets", title: "Change of H′ through learning",
      series: [{ label: "difference", counts: report.difference.counts, colour: colour("--delta") }],
    })
    : el("p", { class: "muted" }, "No parent set has changed yet: record demonstrations first."));
}

async function subjects(object) {
  const box = document.querySelector("#subjects");
  try {
    const rows = await api.get("/progress/subjects", { object });
    box.replaceChildren(rows.length
      ? barList(rows.map((r) => ({ label: r.subject, value: r.demonstrations,
        extra: r.retracted ? ` (+${r.retracted} retracted)` : "" })),
      { title: "Demonstrations per subject", unit: "" })
      : el("p", { class: "muted" }, "No demonstrations of this object yet."));
  } catch (error) {
    if (!(error instanceof ApiError) || error.status !== 401) throw error;
    box.replaceChildren(el("p", { class: "muted" },
      "The log names subjects: set an API token (top right) to see it."));
  }
}

async function changed(object) {
  const rows = await api.get("/progress/changed-plans", { object, limit: 30 });
  const box = document.querySelector("#changed");
  if (!rows.length) {
    box.replaceChildren(el("p", { class: "muted" },
      "Learning has not changed any best plan of this object yet."));
    return;
  }
  const cell = (planned) => (planned
    ? [sequenceSteps(planned.grasps, catalog.grasp),
      el("div", { class: "muted" }, format.probability(planned.policy_probability))]
    : el("span", { class: "muted" }, "none"));
  box.replaceChildren(el("table", {},
    el("thead", {}, el("tr", {}, el("th", {}, "Start → goal"), el("th", {}, "Before"),
      el("th", {}, "After"), el("th", {}, el("span", { class: "visually-hidden" }, "Plan")))),
    el("tbody", {}, rows.map((row) => el("tr", {},
      el("td", {}, `${row.start} → ${row.goal}`), el("td", {}, cell(row.initial)),
      el("td", {}, cell(row.learned)),
      el("td", {}, el("a", { href: `/plan.html?${new URLSearchParams({ start: row.start,
        goal: row.goal, object, policy: "learned", k: 3 })}` }, "Plan")))))));
}

async function advice(object) {
  const [report] = await api.get("/progress", { object });
  const stop = report.stopping;
  const limit = `stop once fewer than ${Math.round(stop.most_changed * 100)} % of its `
    + `${stop.plans} plans change over ${stop.window} recordings`;
  const settled = stop.changed_plans === null
    ? `fewer than ${stop.window} recordings of this object so far, so its plans cannot have `
      + `settled yet (${limit}).`
    : `the last ${stop.window} recordings changed ${stop.changed_plans} of its ${stop.plans} `
      + `generated plans (${limit}).`;
  // One recording rarely flips a plan on its own, so the expected changes of the next query
  // and of the next batch are said apart from the rule, which counts over a window.
  const plans = (count) => (count < 0.005 ? "almost no plan" : `about ${count.toFixed(2)} plans`);
  const next = stop.best_query
    ? ` One more recording of the queue's next query (${stop.best_query.start} → `
      + `${stop.best_query.goal}, chosen by ${stop.strategy}) is expected to flip `
      + `${plans(stop.best_plan_changes)} on its own; the next ${stop.batch_size} recordings `
      + `together, ${plans(stop.batch_plan_changes)}. Plans settle over many recordings, which `
      + `is why the rule looks at ${stop.window} at a time.`
    : " No query is left to ask.";
  document.querySelector("#advice").replaceChildren(
    el("p", { class: stop.stop ? "ok" : "" }, `${stop.stop ? "Stop" : "Keep recording"}: `
      + `${settled}${stop.stop ? "" : next}`),
    el("p", { class: "muted" }, `The posterior expects ${Math.round(stop.plan_agreement * 100)} `
      + "% of the plans to be the ones the subjects would most likely take at every step."),
    el("p", { class: "muted" }, `${report.demonstrations} demonstrations by ${report.subjects} `
      + "subject(s) so far."));
}

async function agreement(object) {
  const answer = await api.get("/agreement", { object, limit: 10 });
  const box = document.querySelector("#agreement");
  if (!answer.parent_sets.length) {
    box.replaceChildren(el("p", { class: "muted" },
      "No parent set has been demonstrated by two subjects yet."));
    return;
  }
  box.replaceChildren(el("table", {},
    el("thead", {}, el("tr", {}, el("th", {}, "Start → goal"), el("th", {}, "Subjects"),
      el("th", {}, "Jensen-Shannon divergence"))),
    el("tbody", {}, answer.parent_sets.map((row) => el("tr", {},
      el("td", {}, `${row.start} → ${row.goal}`), el("td", {}, String(row.subjects)),
      el("td", {}, row.divergence.toFixed(4)))))));
}

async function hard(object) {
  const rows = await api.get("/queries/hard", { object });
  const box = document.querySelector("#hard");
  if (!rows.length) {
    box.replaceChildren(el("p", { class: "muted" },
      "No query of this object has been skipped as “could not do it” by two subjects."));
    return;
  }
  const name = (id) => catalog.grasp(id)?.name ?? "";
  box.replaceChildren(el("table", { id: "hard-table" },
    el("thead", {}, el("tr", {}, ["Start → goal", "Subjects who could not", "Skips", "Last",
      ""].map((h) => el("th", {}, h)))),
    el("tbody", {}, rows.map((row) => el("tr", { dataset: { start: row.start, goal: row.goal } },
      el("td", {}, `${row.start} ${name(row.start)} → ${row.goal} ${name(row.goal)}`),
      el("td", { class: "number" }, String(row.subjects)),
      el("td", { class: "number" }, String(row.skips)),
      el("td", {}, format.time(row.last_at)),
      el("td", {}, el("a", { href: `/expert.html?${new URLSearchParams({ object,
        from: row.start, to: row.goal })}` }, "Expert"), " ",
      el("a", { href: `/plan.html?${new URLSearchParams({ start: row.start, goal: row.goal,
        object, policy: "learned", k: 3 })}` }, "Plan")))))));
}

async function graph(object) {
  const answer = await api.get("/graph", graphObject.checked ? { object } : {});
  const options = { grasp: (id) => catalog.grasp(id) };
  document.querySelector("#graph").replaceChildren(transitionGraph(answer, options));
  document.querySelector("#graph-groups").replaceChildren(graphGroups(answer, options));
}

async function refresh() {
  clearErrors(form);
  const object = form.object.value;
  history.replaceState(null, "", `?object=${encodeURIComponent(object)}${location.hash}`);
  try {
    await Promise.all([entropy(object, form.bins.value), subjects(object), changed(object),
      advice(object), agreement(object), hard(object), graph(object)]);
    document.body.dataset.loaded = object;
  } catch (error) {
    showError(form, error);
  }
}

async function main() {
  initPage();
  catalog = await loadCatalog();
  objectOptions(form.object, catalog.objects);
  form.object.value = new URLSearchParams(location.search).get("object") || "ball";
  form.object.addEventListener("change", refresh);
  form.bins.addEventListener("change", refresh);
  form.addEventListener("submit", (event) => { event.preventDefault(); refresh(); });
  graphObject.addEventListener("change", () => graph(form.object.value)
    .catch((error) => showError(form, error)));
  await refresh();
}

main();
