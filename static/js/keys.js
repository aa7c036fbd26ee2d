// Keyboard shortcuts of a page, shown on the buttons they press. A button names its keys in
// data-keys ("Alt+S", "Ctrl+Enter", "Backspace"; Ctrl is ⌘ on a Mac); they appear on the
// button in a <kbd> (in its .keys element if it has one) and in aria-keyshortcuts, and
// pressing them clicks the button (unless it is disabled).

const MAC = /Mac|iPhone|iPad/.test(navigator.platform);
const SYMBOLS = MAC ? { Alt: "⌥", Ctrl: "⌘", Shift: "⇧", Enter: "↵", Backspace: "⌫" }
  : { Backspace: "⌫" };

/** "Alt+S" as the operator's keyboard says it: "Alt+S" (or "⌥S" on a Mac), "⌫". */
function keyLabel(keys) {
  const parts = keys.split("+").map((part) => SYMBOLS[part] ?? part);
  return parts.join(MAC ? "" : "+");
}

/** The pressed key's name: letters by their position (Alt and Option change the character). */
function keyName(event) {
  if (/^Key[A-Z]$/.test(event.code)) return event.code.slice(3);
  return event.key.length === 1 ? event.key.toUpperCase() : event.key;
}

function matches(keys, event) {
  const parts = keys.split("+");
  const key = parts.pop();
  const wanted = new Set(parts);
  return keyName(event).toLowerCase() === key.toLowerCase()
    && event.altKey === wanted.has("Alt")
    && (event.ctrlKey || event.metaKey) === wanted.has("Ctrl")
    && event.shiftKey === wanted.has("Shift");
}

function typing(target) {
  return target instanceof HTMLElement
    && (target.isContentEditable || target.matches("input, textarea, select"));
}

/**
 * Show each [data-keys] button under `root` its keys, and press it on those keys anywhere on
 * the page. A key without Alt or Ctrl does nothing while the focus is in a field, unless
 * `allowWhileTyping(field)` says so (Backspace in the empty grasp search undoes, but deletes
 * text elsewhere).
 */
export function bindShortcuts(root, { allowWhileTyping = () => false } = {}) {
  const buttons = [...root.querySelectorAll("button[data-keys]")];
  for (const button of buttons) {
    const keys = button.dataset.keys;
    button.setAttribute("aria-keyshortcuts", keys.replace("Ctrl", "Control"));
    const kbd = document.createElement("kbd");
    kbd.textContent = keyLabel(keys);
    kbd.setAttribute("aria-hidden", "true"); // aria-keyshortcuts says it to assistive technology
    const slot = button.querySelector(".keys"); // where the button wants it, else at its end
    if (slot) slot.replaceChildren(kbd);
    else button.append(" ", kbd);
  }
  document.addEventListener("keydown", (event) => {
    const button = buttons.find((b) => matches(b.dataset.keys, event));
    if (!button || event.target.closest?.("dialog")) return; // a dialog has its own keys
    const chord = event.altKey || event.ctrlKey || event.metaKey;
    if (!chord && typing(event.target) && !allowWhileTyping(event.target)) return;
    event.preventDefault();
    if (!button.disabled && !button.closest("[hidden]")) button.click();
  });
}
