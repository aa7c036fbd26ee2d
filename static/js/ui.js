// Small helpers shared by the pages: building DOM, showing API errors next to their fields,
// the header's token button, number formats.

import { adoptTokenFromLink, ApiError, askForToken, storedToken, TOKEN_EVENT, tokenRejected }
  from "./api.js";

/** Create an element: el("button", {type: "button", class: "x", onclick}, "text", child). */
export function el(tag, attributes = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (value === undefined || value === null || value === false) continue;
    if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
    else if (key === "class") node.className = value;
    else if (key === "dataset") Object.assign(node.dataset, value);
    else node.setAttribute(key, value === true ? "" : value);
  }
  node.append(...children.flat().filter((c) => c !== null && c !== undefined && c !== false));
  return node;
}

/** Point an image at `source`, hidden until that picture has loaded: a browser keeps painting
 * the old picture while the new one downloads, which would show it beside the new labels. */
export function showPicture(image, source) {
  if (image.getAttribute("src") === source) return;
  image.dataset.loading = "true";
  const settle = () => {
    if (image.getAttribute("src") === source) delete image.dataset.loading;
  };
  image.addEventListener("load", settle, { once: true });
  image.addEventListener("error", settle, { once: true });
  image.src = source;
}

/** An SVG element with attributes. */
export function svg(tag, attributes = {}, ...children) {
  const node = document.createElementNS("http://www.w3.org/2000/svg", tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (value !== undefined && value !== null) node.setAttribute(key, value);
  }
  node.append(...children.flat().filter(Boolean));
  return node;
}

/** Remove earlier error messages in a form. */
export function clearErrors(form) {
  for (const message of form.querySelectorAll(".field-error, .form-error")) {
    message.textContent = "";
    message.hidden = true;
  }
  for (const field of form.querySelectorAll("[aria-invalid]")) field.removeAttribute("aria-invalid");
}

/** Remove the error shown for one field (once the operator changes it, it is stale). */
export function clearFieldError(form, field) {
  for (const message of form.querySelectorAll(`[data-error-for="${CSS.escape(field)}"]`)) {
    message.textContent = "";
    message.hidden = true;
  }
  form.querySelector(`[name="${CSS.escape(field)}"]`)?.removeAttribute("aria-invalid");
}

/** Show an error: each API field message beside [data-error-for=field], the rest at the form. */
export function showError(form, error) {
  clearErrors(form);
  const messages = error instanceof ApiError ? error.fieldMessages() : new Map([["", error.message]]);
  const general = [];
  let focus = null;
  for (const [field, message] of messages) {
    const slot = field && form.querySelector(`[data-error-for="${CSS.escape(field)}"]`);
    if (!slot) {
      general.push(field ? `${field}: ${message}` : message);
      continue;
    }
    slot.textContent = message;
    slot.hidden = false;
    const input = form.querySelector(`[name="${CSS.escape(field)}"]`);
    if (input) {
      input.setAttribute("aria-invalid", "true");
      focus ??= input;
    }
  }
  const box = form.querySelector(".form-error");
  if (general.length && box) {
    box.textContent = general.join(" ");
    box.hidden = false;
  }
  (focus || (general.length ? box : null))?.focus?.();
}

/** Show a modal dialog; resolves whether the operator closed it with the button valued `yes`
 * (else the focus goes back to `declined`, the control that opened it). */
export function confirmed(dialog, yes, declined) {
  dialog.returnValue = "";
  return new Promise((resolve) => {
    dialog.onclose = () => {
      const agreed = dialog.returnValue === yes;
      if (!agreed) declined?.focus();
      resolve(agreed);
    };
    dialog.showModal();
  });
}

/** Run an async action for a button: disabled while it runs, errors shown in the form. */
export async function busy(button, action) {
  button.disabled = true;
  button.setAttribute("aria-busy", "true");
  try {
    return await action();
  } finally {
    button.disabled = false;
    button.removeAttribute("aria-busy");
  }
}

export const format = {
  probability: (p) => (p >= 0.001 ? p.toFixed(3) : p.toExponential(1)),
  entropy: (h) => h.toFixed(3),
  time: (iso) => new Date(iso).toLocaleString(undefined, {
    year: "numeric", month: "short", day: "numeric", hour: "2-digit", minute: "2-digit" }),
  clock: (iso) => new Date(iso).toLocaleTimeString(undefined,
    { hour: "2-digit", minute: "2-digit", hourCycle: "h23" }),
};

/** Ask for the station's token (the header's button, or a page's own "Set token"). */
export function chooseToken() {
  return askForToken("Enter the token this station should use.");
}

/** Header (templates/layout.html): adopt a #token= link, let the operator set the token. */
export function initPage() {
  adoptTokenFromLink();
  const button = document.querySelector("#token-button");
  if (!button) return;
  const label = () => {
    button.textContent = storedToken() ? "Token ✓" : "Set token";
    button.title = storedToken() ? "An API token is set for this browser's tabs; click to change it"
      : tokenRejected() ? "The token of this station was not accepted; click to enter another"
        : "Recording and the demonstration log need an API token";
  };
  button.addEventListener("click", chooseToken);
  addEventListener(TOKEN_EVENT, label);
  label();
}

/** A grasp as "22 Tripod". */
export function graspLabel(grasp) {
  return `${grasp.id} ${grasp.name}`;
}

/** A grasp sequence as its numbers "24 → 8 → 20"; hovering a number names its grasp, and
 * hovering the sequence names them all. `grasp(id)` gives a grasp of the catalog. */
export function sequenceSteps(ids, grasp) {
  const labels = ids.map((id) => (grasp(id) ? graspLabel(grasp(id)) : String(id)));
  return el("span", { class: "seq", title: labels.join(" → ") }, ids.flatMap((id, index) => [
    index ? el("span", { class: "to", "aria-hidden": "true" }, "→") : null,
    el("abbr", { class: "step", title: labels[index] }, String(id))]));
}
