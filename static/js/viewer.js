// The 3D hand of this page: a session of the viser viewer that runs beside the API. The page
// embeds viser's own client (served by the app at /viewer/client/, trimmed by
// /css/viewer-embed.css) with the session id in its websocket URL, and moves the hand through
// REST calls on that session, so every tab has a hand of its own.
//
// Software WebGL needs seconds to start the view and shares the page's thread: the page opens
// the session first (commands are kept and shown when the view connects), shows its own
// content, then embeds the view; until the view shows the hand, a thumbnail of the grasp
// stands in for it.

import { api, ApiError } from "./api.js";
import { thumbnailUrl } from "./catalog.js";
import { el, showPicture } from "./ui.js";

const POLL_MS = 400;
// After the client connects, the hand's meshes arrive and are drawn within a few frames.
const DRAW_FRAMES = 3;
const SPEEDS = [0.25, 0.5, 1, 2];
const VIEWS = [
  { view: "reset", label: "Reset view", title: "Frame the hand and the object from the default side" },
  { view: "palm", label: "Palm", title: "Look at the palm" },
  { view: "side", label: "Side", title: "Look from the thumb side" },
  { view: "top", label: "Top", title: "Look down the fingers" },
];

export class HandView {
  /** container: an element to fill; caption(status) returns the text under the view. */
  constructor(container, { caption = () => "" } = {}) {
    this.container = container;
    this.caption = caption;
    this.session = null;
    this.port = null;
    this.embedded = false; // whether the page asked for the view (it is kept across sessions)
    this.status = null;
    this.timer = null;
    this.asked = 0; // requests sent, and the newest whose answer is shown: a late answer to an
    this.shown = 0; // older request (a poll crossing a command) must not undo a newer one
    this.frame = el("div", { class: "viewer-frame" });
    this.picture = el("img", { alt: "", width: "192", height: "192", hidden: "" });
    this.placeholder = el("div", { class: "viewer-placeholder", role: "status" },
      this.picture, el("span", {}, "Starting the 3D view…"));
    this.views = el("div", { class: "viewer-views", role: "group", "aria-label": "Camera" },
      ...VIEWS.map(({ view, label, title }) => el("button", {
        type: "button", title, "data-view": view,
        onclick: () => this.look(view) }, label)));
    this.stage = el("div", { class: "viewer-stage" }, this.frame, this.placeholder, this.views);
    this.label = el("p", { class: "viewer-caption", "aria-live": "polite" });
    this.back = el("button", { type: "button", title: "Previous grasp", "aria-label": "Previous grasp",
      onclick: () => this.step(-1) }, "◀");
    this.toggle = el("button", { type: "button", onclick: () => this.playPause() }, "Pause");
    this.forward = el("button", { type: "button", title: "Next grasp", "aria-label": "Next grasp",
      onclick: () => this.step(1) }, "▶");
    this.repeat = el("input", { type: "checkbox", onchange: () => this.replay() });
    this.speed = el("select", { "aria-label": "Playback speed", title: "Playback speed",
      onchange: () => this.command("speed", { speed: Number(this.speed.value) }) },
      ...SPEEDS.map((speed) => new Option(`${speed}×`, String(speed), speed === 1, speed === 1)));
    this.controls = el("div", { class: "viewer-controls", role: "group", "aria-label": "Playback" },
      this.back, this.toggle, this.forward, el("label", {}, this.repeat, "Repeat"), this.speed);
    container.replaceChildren(this.stage, this.controls, this.label);
    container.dataset.ready = "false";
    this.render();
  }

  /** Open a session (no view yet: `embed` adds it once the page has shown its content). */
  async start() {
    const info = await api.get("/viewer");
    if (!info.enabled) {
      this.frame.replaceChildren(el("p", { class: "viewer-off" },
        "The 3D viewer is off (the lab was started with --viewer-port 0)."));
      this.placeholder.hidden = this.views.hidden = this.controls.hidden = true;
      this.container.dataset.viewer = "off";
      return;
    }
    await this.openSession();
  }

  async openSession() {
    const { session, port } = await api.post("/viewer/sessions");
    this.session = session;
    this.port = port;
    this.container.dataset.session = session;
    this.container.dataset.connected = "false";
    if (this.embedded) this.embed();
  }

  /** Embed the view (after the page's own content: software WebGL blocks the page a while). */
  embed() {
    if (!this.session) return;
    this.embedded = true;
    const socket = `ws://${location.hostname}:${this.port}/?sid=${this.session}`;
    const frame = el("iframe", {
      src: `/viewer/client/?websocket=${encodeURIComponent(socket)}`,
      title: "3D view of the hand", tabindex: "-1", loading: "eager",
    });
    this.frame.replaceChildren(frame);
    this.setReady(false);
    this.watchConnection(frame);
  }

  /** Poll until the embedded client has connected (data-connected="true"), then let it draw
   * the hand before the placeholder goes (data-ready="true"). */
  async watchConnection(frame) {
    const session = this.session;
    for (let tries = 0; tries < 150 && session === this.session; tries += 1) {
      const status = await this.ask("GET", "");
      if (status?.clients > 0) {
        this.container.dataset.connected = "true";
        await drawn(frame.contentWindow, DRAW_FRAMES);
        if (session === this.session) this.setReady(true);
        return;
      }
      await new Promise((resolve) => setTimeout(resolve, POLL_MS));
    }
  }

  setReady(ready) {
    this.container.dataset.ready = String(ready);
    this.placeholder.hidden = ready;
  }

  /** Show one grasp (with the object in the hand). */
  show(grasp, object) {
    return this.command("show", { grasp, object: object || null });
  }

  /** Play a sequence grasp by grasp; loop (or the Repeat box) to repeat it. */
  play(grasps, object, loop = false) {
    return this.command("play", { grasps, object: object || null, loop: loop || this.repeat.checked });
  }

  /** Blank the caption and the stand-in picture until the next command's answer: what they
   * show belongs to what the page showed before (answers to earlier requests are dropped). */
  forgetShown() {
    clearTimeout(this.timer);
    this.shown = this.asked;
    this.status = null;
    this.render();
    this.picture.hidden = true;
  }

  /** Frame the camera on the hand and the object from a view: reset, palm, side or top. */
  look(view) {
    return this.command("camera", { view });
  }

  /** Play the current sequence again from its start (after Repeat changed). */
  replay() {
    const command = this.status?.command;
    if (command?.kind === "sequence") this.play(command.grasps, command.object, this.repeat.checked);
  }

  playPause() {
    const status = this.status;
    if (!status || status.command.kind !== "sequence") return null;
    if (status.playing) return this.command("pause");
    if (!status.paused && status.frame + 1 >= status.frames) return this.replay();
    return this.command("resume");
  }

  step(direction) {
    return this.command("step", { direction });
  }

  command(name, body) {
    if (!this.session) return null;
    return this.ask("POST", `/${name}`, body ?? undefined);
  }

  /** Send a request on the session and show its answer unless a newer one is shown already. */
  async ask(method, path, body) {
    const ticket = ++this.asked;
    const status = await this.call(method, path, body);
    if (status && ticket > this.shown) {
      this.shown = ticket;
      this.update(status);
    }
    return status;
  }

  /** One request on the session; a session the server forgot (restart) is opened again. */
  async call(method, path, body) {
    const target = `/viewer/sessions/${this.session}${path}`;
    try {
      return method === "GET" ? await api.get(target) : await api.post(target, body);
    } catch (error) {
      if (!(error instanceof ApiError) || error.status !== 404 || path === "") throw error;
      await this.openSession();
      return method === "GET" ? api.get(`/viewer/sessions/${this.session}`)
        : api.post(`/viewer/sessions/${this.session}${path}`, body);
    }
  }

  update(status) {
    this.status = status;
    this.render();
    clearTimeout(this.timer);
    if (status.playing) this.timer = setTimeout(() => this.ask("GET", ""), POLL_MS);
  }

  render() {
    const status = this.status;
    const sequence = status?.command.kind === "sequence";
    this.back.disabled = this.forward.disabled = this.toggle.disabled = !sequence;
    this.toggle.textContent = status?.playing ? "Pause" : "Play";
    this.container.dataset.playing = String(Boolean(status?.playing));
    if (status) this.speed.value = String(status.speed);
    this.label.textContent = status ? this.caption(status) : "";
    this.label.title = this.label.textContent;
    // The stand-in picture: the grasp shown (the first of a sequence) holding the object.
    const command = status?.command;
    if (command?.grasps.length) {
      const source = thumbnailUrl(command.grasps[Math.floor(status.grasp_position)] ?? command.grasps[0],
        command.object);
      showPicture(this.picture, source);
      this.picture.hidden = false;
    }
  }
}

/** Resolve after `count` animation frames of a window (the embedded view's). */
function drawn(view, count) {
  return new Promise((resolve) => {
    const next = (left) => (left ? view.requestAnimationFrame(() => next(left - 1)) : resolve());
    if (view) next(count); else resolve();
  });
}

/** The caption of a view, naming grasps and object: "Medium Wrap → Lateral, pen: holding
 * Lateral (2 of 2)". `catalog` has grasp(id) and object(id). */
export function viewCaption(status, catalog) {
  const { kind, grasps, object } = status.command;
  const name = (id) => catalog.grasp(id)?.name ?? String(id);
  const held = object ? `, ${(catalog.object(object)?.name ?? object).toLowerCase()}` : "";
  if (kind === "grasp") return `${name(grasps[0])} (${grasps[0]})${held}.`;
  if (kind !== "sequence") return "";
  return `${grasps.map(name).join(" → ")}${held}: ${sequencePosition(status, name)}.`;
}

/** Where playback is: "holding Tripod (2 of 3)", between grasps "Tripod → Stick (2 → 3 of 3)". */
export function sequencePosition(status, name = String) {
  const { grasps } = status.command;
  const count = grasps.length;
  const at = status.grasp_position;
  if (Number.isInteger(at) || count < 2) {
    const index = Math.round(at);
    return `holding ${name(grasps[index])} (${index + 1} of ${count})`;
  }
  const from = Math.floor(at);
  return `${name(grasps[from])} → ${name(grasps[from + 1])} (${from + 1} → ${from + 2} of ${count})`;
}
