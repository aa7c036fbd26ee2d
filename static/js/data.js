// Data: the demonstration log with filters (object, subject by its start in any case, dates),
// retraction with a confirmation, the queries skipped with a reason under the same filters,
// and downloads of the policy tables, of the log and of the skips.

import { api, ApiError } from "./api.js";
import { loadCatalog, objectOptions } from "./catalog.js";
import { markRetracted } from "./session.js";
import { SKIP_REASONS } from "./skip-reasons.js";
import {
  busy, clearErrors, clearFieldError, confirmed, el, format, initPage, sequenceSteps, showError,
} from "./ui.js";

const LOG_REASON = "The demonstration log names the subjects: it needs an API token of the lab.";

const PAGE = 50;
const SKIPS_SHOWN = 100;
const form = document.querySelector("#filters");
const log = document.querySelector("#log");
const message = document.querySelector("#data-message");
const dialog = document.querySelector("#retract-dialog");
let catalog;
let offset = 0;

/** Local midnight of a yyyy-mm-dd input as an ISO time with its offset (next day: +1). */
function localMidnight(value, days = 0) {
  if (!value) return undefined;
  const [year, month, day] = value.split("-").map(Number);
  return new Date(year, month - 1, day + days).toISOString();
}

function filters() {
  return {
    object: form.object.value || undefined,
    subject_prefix: form.subject_prefix.value.trim() || undefined,
    created_from: localMidnight(form.created_from.value),
    created_before: localMidnight(form.created_before.value, 1),
    include_retracted: form.include_retracted.checked,
  };
}

/** The filters the skips share with the log (retraction does not apply), and the reason. */
function skipFilters() {
  const { include_retracted: _, ...shared } = filters();
  return { ...shared, reason: document.querySelector("#skip-reason").value || undefined };
}

/** A To date before the From date matches nothing: say so beside To (null when fine). */
function datesProblem() {
  const from = form.created_from.value;
  const to = form.created_before.value;
  if (!from || !to || from <= to) return null;
  return new ApiError(422, [{ loc: ["query", "created_before"],
    msg: `To (${to}) is before From (${from}): choose a To date on or after From.` }]);
}

/** Check the dates as they change; true when they are usable. */
function checkDates() {
  const problem = datesProblem();
  if (problem) showError(form, problem);
  else clearFieldError(form, "created_before");
  return !problem;
}

async function load() {
  clearErrors(form);
  if (!checkDates()) {
    document.querySelector("#count").textContent = "";
    log.replaceChildren(el("p", { class: "muted" }, "Nothing shown: fix the dates."));
    return;
  }
  try {
    const page = await api.get("/demonstrations", { ...filters(), offset, limit: PAGE },
      { askReason: LOG_REASON });
    render(page);
    await loadSkips();
  } catch (error) {
    showError(form, error);
  }
}

function render(page) {
  document.querySelector("#count").textContent = `${page.total} demonstration${page.total === 1 ? "" : "s"}`;
  const last = Math.min(page.offset + page.items.length, page.total);
  document.querySelector("#page").textContent = page.total
    ? `${page.offset + 1}–${last} of ${page.total}` : "";
  document.querySelector("#previous").disabled = page.offset === 0;
  document.querySelector("#next").disabled = last >= page.total;
  document.querySelector(".pager").hidden = !page.total;
  if (!page.items.length) {
    log.replaceChildren(el("p", { class: "muted" }, "No demonstration matches these filters."));
    return;
  }
  log.replaceChildren(el("table", { id: "log-table" },
    el("thead", {}, el("tr", {}, ["#", "Recorded", "Object", "Sequence", "Subject", "Operator",
      "Notes", "Status", ""].map((h) => el("th", {}, h)))),
    el("tbody", {}, page.items.map(row))));
}

/** Each skips request's number: an answer to an older one (slower, for other filters) is
 * dropped, never drawn over the newer. */
let skipsRequest = 0;

async function loadSkips() {
  const box = document.querySelector("#skips");
  const asked = ++skipsRequest;
  const page = await api.get("/queries/skips", { ...skipFilters(), limit: SKIPS_SHOWN },
    { askReason: LOG_REASON });
  if (asked !== skipsRequest) return;
  document.querySelector("#skip-count").textContent = page.total > page.items.length
    ? `newest ${page.items.length} of ${page.total} (the CSV has all)`
    : `${page.total} skip${page.total === 1 ? "" : "s"}`;
  if (!page.items.length) {
    box.replaceChildren(el("p", { class: "muted" }, "No skipped query matches these filters."));
    return;
  }
  const name = (id) => catalog.grasp(id)?.name ?? "";
  box.replaceChildren(el("table", { id: "skips-table" },
    el("thead", {}, el("tr", {}, ["#", "Skipped", "Object", "Start → goal", "Subject", "Reason",
      "Notes", "Operator"].map((h) => el("th", {}, h)))),
    el("tbody", {}, page.items.map((item) => el("tr", { dataset: { id: item.id } },
      el("td", { class: "number" }, String(item.id)),
      el("td", {}, format.time(item.created_at)),
      el("td", {}, catalog.object(item.object)?.name ?? item.object),
      el("td", {}, el("abbr", { title: `${name(item.start)} → ${name(item.goal)}` },
        `${item.start} → ${item.goal}`)),
      el("td", {}, item.subject || el("span", { class: "muted" }, "—")),
      el("td", { class: "reason" }, SKIP_REASONS[item.reason] ?? item.reason),
      el("td", {}, item.notes),
      el("td", {}, item.operator))))));
}

function row(item) {
  const retracted = Boolean(item.retracted_at);
  return el("tr", { class: retracted ? "retracted" : "", dataset: { id: item.id } },
    el("td", { class: "number" }, String(item.id)),
    el("td", {}, format.time(item.created_at)),
    el("td", {}, catalog.object(item.object)?.name ?? item.object),
    el("td", {}, sequenceSteps(item.sequence, catalog.grasp)),
    el("td", {}, item.subject),
    el("td", {}, item.operator),
    el("td", {}, item.notes),
    el("td", { class: "status" }, retracted ? `retracted ${format.time(item.retracted_at)}` : "counted"),
    el("td", { class: "actions-cell" }, retracted ? "" : el("button", {
      type: "button", class: "danger", "aria-label": `Retract demonstration ${item.id}`,
      onclick: (event) => confirmRetract(item, event.currentTarget),
    }, "Retract")));
}

async function confirmRetract(item, button) {
  document.querySelector("#retract-what").textContent = `#${item.id}: `
    + `${catalog.object(item.object)?.name ?? item.object}, ${item.sequence.join(" → ")}, `
    + `subject ${item.subject}, recorded ${format.time(item.created_at)}.`;
  if (!(await confirmed(dialog, "retract", button))) return;
  try {
    await api.delete(`/demonstrations/${item.id}`, { askReason: LOG_REASON });
    markRetracted(item.id); // the Record page's session count (this tab) leaves it out
    message.textContent = `Demonstration #${item.id} retracted; its counts were subtracted.`;
    await load();
    log.querySelector(`tr[data-id="${item.id}"] td`)?.setAttribute("tabindex", "-1");
    log.querySelector(`tr[data-id="${item.id}"] td`)?.focus();
  } catch (error) {
    message.textContent = `Could not retract #${item.id}: ${error.message}`;
  }
}

async function download(button, path, query, options) {
  const bar = document.querySelector("#download-progress");
  const status = document.querySelector("#download-status span");
  await busy(button, async () => {
    bar.hidden = false;
    bar.removeAttribute("value");
    status.textContent = `Preparing ${button.textContent.trim()}…`;
    try {
      const { name, bytes } = await api.download(path, query, (fraction) => {
        if (fraction === null) bar.removeAttribute("value");
        else bar.value = fraction;
      }, options);
      status.textContent = `Saved ${name} (${(bytes / 1024).toFixed(1)} KiB).`;
    } catch (error) {
      status.textContent = `Download failed: ${error.message}`;
    } finally {
      bar.hidden = true;
    }
  });
}

async function main() {
  initPage();
  catalog = await loadCatalog();
  objectOptions(form.object, catalog.objects, { value: "", label: "All objects" });
  form.addEventListener("submit", (event) => {
    event.preventDefault();
    offset = 0;
    message.textContent = "";
    load();
  });
  form.addEventListener("reset", () => setTimeout(() => { offset = 0; load(); }));
  document.querySelector("#previous").addEventListener("click", () => {
    offset = Math.max(0, offset - PAGE);
    load();
  });
  document.querySelector("#next").addEventListener("click", () => {
    offset += PAGE;
    load();
  });
  for (const button of document.querySelectorAll("[data-export]")) {
    button.addEventListener("click", () => download(button, "/policy/export",
      { format: button.dataset.export, policy: document.querySelector("#export-policy").value }));
  }
  for (const [id, path] of [["#download-log", "/demonstrations/export.csv"],
    ["#download-log-json", "/demonstrations/export.json"]]) {
    const logButton = document.querySelector(id);
    logButton.addEventListener("click", () => {
      if (checkDates()) download(logButton, path, filters(), { askReason: LOG_REASON });
    });
  }
  const skipsButton = document.querySelector("#download-skips");
  skipsButton.addEventListener("click", () => {
    if (checkDates()) {
      download(skipsButton, "/queries/skips/export.csv", skipFilters(), { askReason: LOG_REASON });
    }
  });
  document.querySelector("#skip-reason").addEventListener("change", () =>
    loadSkips().catch((error) => showError(form, error)));
  for (const input of [form.created_from, form.created_before]) {
    input.addEventListener("change", checkDates);
  }
  await load();
}

main();
