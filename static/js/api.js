// The one place the pages talk to the REST API: JSON in and out, errors as ApiError, and the
// API token (Authorization: Bearer ...), kept in localStorage so that every tab of the station
// shares it (set or forgotten in one, the others follow). A token is asked for only by
// requests that need one (they pass `askReason`); a token the server refuses is forgotten, and
// reads that do not need it are sent again without it.

const API = "/api/v1";
const TOKEN_KEY = "inhand.token";
/** Fired on window whenever the tab's token is set, changed or forgotten. */
export const TOKEN_EVENT = "inhand:token";
const REJECTED = "The token this station had was not accepted: it is unknown or has been revoked.";
let rejected = false; // the last token was refused by the server (and forgotten)

/** An error answer of the API: status and FastAPI's detail list [{loc, msg}]. */
export class ApiError extends Error {
  constructor(status, detail) {
    const items = Array.isArray(detail) ? detail : [{ loc: [], msg: String(detail) }];
    super(items.map((d) => d.msg).join("; ") || `HTTP ${status}`);
    this.status = status;
    this.items = items;
  }

  /** The message for each field named by the API (the last non-numeric part of loc). */
  fieldMessages() {
    const fields = new Map();
    for (const item of this.items) {
      const names = (item.loc || []).filter((p) => typeof p === "string");
      const field = names.length > 1 ? names[names.length - 1] : "";
      fields.set(field, [fields.get(field), item.msg].filter(Boolean).join("; "));
    }
    return fields;
  }
}

export function storedToken() {
  return localStorage.getItem(TOKEN_KEY);
}

/** Keep (or with null forget) the station's token; `refused`: the server did not accept it. */
export function storeToken(token, { refused = false } = {}) {
  if (token) localStorage.setItem(TOKEN_KEY, token.trim());
  else localStorage.removeItem(TOKEN_KEY);
  rejected = refused;
  dispatchEvent(new Event(TOKEN_EVENT));
}

// Another tab of the station set or forgot the token: this one follows.
addEventListener("storage", (event) => {
  if (event.key === TOKEN_KEY || event.key === null) dispatchEvent(new Event(TOKEN_EVENT));
});

/** Whether the server refused the last token of this station (so it was forgotten). */
export function tokenRejected() {
  return rejected;
}

/** `inhand serve` prints a link with #token=...: keep it for the station, then hide it. */
export function adoptTokenFromLink() {
  const params = new URLSearchParams(location.hash.slice(1));
  if (!params.has("token")) return;
  storeToken(params.get("token"));
  params.delete("token");
  const rest = params.toString();
  history.replaceState(null, "", location.pathname + location.search + (rest ? `#${rest}` : ""));
}

let asking = null; // one token dialog at a time, shared by concurrent requests

/** Ask the operator for a token (why: `reason`); resolves to it, or null if they cancel. */
export function askForToken(reason) {
  if (asking) return asking;
  const dialog = document.createElement("dialog");
  dialog.className = "token-dialog";
  dialog.innerHTML = `
    <form method="dialog">
      <h2>API token</h2>
      <p class="reason"></p>
      <label for="token-input">Token for this station</label>
      <input id="token-input" name="token" type="password" autocomplete="off" required>
      <p class="hint">The lab's admin gives each station its token (made with
        <code>inhand token create --role operator</code>; the link <code>inhand serve</code>
        prints carries one). It is kept for every tab of this browser until you forget it.</p>
      <div class="actions">
        <button type="button" class="cancel">Cancel</button>
        <button value="save" class="primary">Use token</button>
      </div>
    </form>`;
  dialog.querySelector(".reason").textContent = rejected ? `${REJECTED} ${reason}` : reason;
  dialog.querySelector(".cancel").addEventListener("click", () => dialog.close("cancel"));
  document.body.append(dialog);
  asking = new Promise((resolve) => {
    dialog.addEventListener("close", () => {
      const token = dialog.returnValue === "save" ? dialog.querySelector("input").value.trim() : "";
      dialog.remove();
      asking = null;
      if (token) storeToken(token);
      resolve(token || null);
    });
  });
  dialog.showModal();
  return asking;
}

function url(path, query) {
  const target = new URL(API + path, location.origin);
  for (const [key, value] of Object.entries(query || {})) {
    if (value !== undefined && value !== null && value !== "") target.searchParams.set(key, value);
  }
  return target;
}

/** The answer's error; a refused or missing token is said in an operator's words. */
async function errorOf(response, sentToken) {
  let detail = `${response.status} ${response.statusText}`;
  try {
    const body = await response.json();
    detail = body.detail ?? detail;
  } catch {
    // not JSON: keep the status line
  }
  const error = new ApiError(response.status, detail);
  if (response.status === 401) {
    return new ApiError(401, sentToken ? REJECTED
      : "This needs an API token: press “Set token” at the top right.");
  }
  if (response.status === 403) {
    return new ApiError(403, `The token of this station may not do this (${error.message}).`);
  }
  return error;
}

/**
 * Send one request (a JSON `body`, or a `raw` {body, type} such as a file) and return the
 * Response. A refused token is forgotten; then a request with `askReason` asks the operator
 * for a token (once) and is sent again with it, any other is sent again without a token
 * (reads are open unless the lab says otherwise).
 */
async function send(method, path, { query, body, raw, headers = {}, keepalive = false,
  askReason = null } = {}) {
  for (let attempt = 0; ; attempt += 1) {
    const sent = { ...headers };
    const token = storedToken();
    if (token) sent.Authorization = `Bearer ${token}`;
    if (body !== undefined) sent["Content-Type"] = "application/json";
    if (raw) sent["Content-Type"] = raw.type;
    const response = await fetch(url(path, query), {
      method, headers: sent, keepalive,
      body: raw ? raw.body : body === undefined ? undefined : JSON.stringify(body),
    });
    if (response.ok) return response;
    const error = await errorOf(response, Boolean(token));
    if (response.status !== 401) throw error;
    if (token) storeToken(null, { refused: true });
    if (attempt > 0 || keepalive) throw error;
    if (askReason ? !(await askForToken(askReason)) : !token) throw error;
  }
}

async function json(method, path, options) {
  const response = await send(method, path, options);
  return response.status === 204 ? null : response.json();
}

export const api = {
  get: (path, query, options = {}) => json("GET", path, { ...options, query }),
  post: (path, body, options = {}) => json("POST", path, { ...options, body }),
  put: (path, body, options = {}) => json("PUT", path, { ...options, body }),
  delete: (path, options = {}) => json("DELETE", path, options),
  /** POST a file (or any Blob) as it is, with its media type; JSON answer. */
  upload: (path, file, type, query) => json("POST", path, { query, raw: { body: file, type } }),

  /** Download a file (exports need the token, so no plain link); onProgress(0..1 or null). */
  async download(path, query, onProgress, options = {}) {
    const response = await send("GET", path, { ...options, query });
    const total = Number(response.headers.get("Content-Length")) || 0;
    const reader = response.body.getReader();
    const chunks = [];
    let received = 0;
    for (;;) {
      const { done, value } = await reader.read();
      if (done) break;
      chunks.push(value);
      received += value.length;
      onProgress?.(total ? received / total : null);
    }
    const disposition = response.headers.get("Content-Disposition") || "";
    const name = /filename="([^"]+)"/.exec(disposition)?.[1] || path.split("/").pop();
    const link = document.createElement("a");
    link.href = URL.createObjectURL(new Blob(chunks, { type: response.headers.get("Content-Type") }));
    link.download = name;
    document.body.append(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(link.href), 10000);
    return { name, bytes: received };
  },
};
