// Data: the demonstration log with filters (object, subject, dates), retraction with a
// confirmation, and downloads of the policy tables and of the log.

import { api } from "./api.js";
import { loadCatalog, objectOptions } from "./catalog.js";
import { busy, clearErrors, el, format, initPage, showError } from "./ui.js";

const PAGE = 50;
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
    subject: form.subject.value.trim() || undefined,
    created_from: localMidnight(form.created_from.value),
    created_before: localMidnight(form.created_before.value, 1),
    include_retracted: form.include_retracted.checked,
  };
}

async function load() {
  clearErrors(form);
  try {
    const page = await api.get("/demonstrations", { ...filters(), offset, limit: PAGE });
    render(page);
  } catch (error) {
    showError(form, error);
  }
}

function sequence(ids) {
  return el("span", { class: "seq" }, ids.flatMap((id, index) => [
    index ? el("span", { class: "to", "aria-hidden": "true" }, "→") : null,
    el("span", { class: "step", title: catalog.grasp(id)?.name }, String(id))]));
}

function render(page) {
  document.querySelector("#count").textContent = `${page.total} demonstration${page.total === 1 ? "" : "s"}`;
  const last = Math.min(page.offset + page.items.length, page.total);
  document.querySelector("#page").textContent = page.total
    ? `${page.offset + 1}–${last} of ${page.total}` : "";
  document.querySelector("#previous").disabled = page.offset === 0;
  document.querySelector("#next").disabled = last >= page.total;
  if (!page.items.length) {
    log.replaceChildren(el("p", { class: "muted" }, "No demonstration matches these filters."));
    return;
  }
  log.replaceChildren(el("table", { id: "log-table" },
    el("thead", {}, el("tr", {}, ["#", "Recorded", "Object", "Sequence", "Subject", "Operator",
      "Notes", "Status", ""].map((h) => el("th", {}, h)))),
    el("tbody", {}, page.items.map(row))));
}

function row(item) {
  const retracted = Boolean(item.retracted_at);
  return el("tr", { class: retracted ? "retracted" : "", dataset: { id: item.id } },
    el("td", { class: "number" }, String(item.id)),
    el("td", {}, format.time(item.created_at)),
    el("td", {}, catalog.object(item.object)?.name ?? item.object),
    el("td", {}, sequence(item.sequence)),
    el("td", {}, item.subject),
    el("td", {}, item.operator),
    el("td", {}, item.notes),
    el("td", { class: "status" }, retracted ? `retracted ${format.time(item.retracted_at)}` : "counted"),
    el("td", { class: "actions-cell" }, retracted ? "" : el("button", {
      type: "button", class: "danger", "aria-label": `Retract demonstration ${item.id}`,
      onclick: (event) => confirmRetract(item, event.currentTarget),
    }, "Retract")));
}

function confirmRetract(item, button) {
  document.querySelector("#retract-what").textContent = `#${item.id}: `
    + `${catalog.object(item.object)?.name ?? item.object}, ${item.sequence.join(" → ")}, `
    + `subject ${item.subject}, recorded ${format.time(item.created_at)}.`;
  dialog.returnValue = "";
  dialog.onclose = async () => {
    if (dialog.returnValue !== "retract") {
      button.focus();
      return;
    }
    try {
      await api.delete(`/demonstrations/${item.id}`);
      message.textContent = `Demonstration #${item.id} retracted; its counts were subtracted.`;
      await load();
      log.querySelector(`tr[data-id="${item.id}"] td`)?.setAttribute("tabindex", "-1");
      log.querySelector(`tr[data-id="${item.id}"] td`)?.focus();
    } catch (error) {
      message.textContent = `Could not retract #${item.id}: ${error.message}`;
    }
  };
  dialog.showModal();
}

async function download(button, path, query) {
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
      });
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
  const logButton = document.querySelector("#download-log");
  logButton.addEventListener("click", () => download(logButton, "/demonstrations/export.csv",
    filters()));
  await load();
}

main();
