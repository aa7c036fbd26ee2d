// The 3D hand of this page: a session of the viser viewer that runs beside the API. The page
// embeds viser's own client (served by the app at /viewer/client/) with the session id in
// its websocket URL, and moves the hand through REST calls on that session, so every tab has
// a hand of its own.

import { api, ApiError } from "./api.js";
import { el } from "./ui.js";

const POLL_MS = 400;

export class HandView {
  /** container: an element to fill; caption(status) returns the text under the view. */
  constructor(container, { caption = () => "" } = {}) {
    this.container = container;
    this.caption = caption;
    this.session = null;
    this.status = null;
    this.timer = null;
    this.asked = 0; // requests sent, and the newest whose answer is shown: a late answer to an
    this.shown = 0; // older request (a poll crossing a command) must not undo a newer one
    this.frame = el("div", { class: "viewer-frame" });
    this.label = el("p", { class: "viewer-caption", "aria-live": "polite" });
    this.back = el("button", { type: "button", title: "Previous grasp", "aria-label": "Previous grasp",
      onclick: () => this.step(-1) }, "◀");
    this.toggle = el("button", { type: "button", onclick: () => this.playPause() }, "Pause");
    this.forward = el("button", { type: "button", title: "Next grasp", "aria-label": "Next grasp",
      onclick: () => this.step(1) }, "▶");
    this.repeat = el("input", { type: "checkbox", onchange: () => this.replay() });
    this.controls = el("div", { class: "viewer-controls", role: "group", "aria-label": "Playback" },
      this.back, this.toggle, this.forward, el("label", {}, this.repeat, "Repeat"));
    container.replaceChildren(this.frame, this.controls, this.label);
    this.render();
  }

  /** Open a session and embed the viewer; resolves once the view is set up (not connected). */
  async start() {
    const info = await api.get("/viewer");
    if (!info.enabled) {
      this.frame.replaceChildren(el("p", { class: "viewer-off" },
        "The 3D viewer is off (the lab was started with --viewer-port 0)."));
      this.container.dataset.viewer = "off";
      this.controls.hidden = true;
      return;
    }
    await this.openSession();
  }

  async openSession() {
    const { session, port } = await api.post("/viewer/sessions");
    this.session = session;
    const socket = `ws://${location.hostname}:${port}/?sid=${session}`;
    const frame = el("iframe", {
      src: `/viewer/client/?websocket=${encodeURIComponent(socket)}`,
      title: "3D view of the hand", tabindex: "-1", loading: "eager",
    });
    this.frame.replaceChildren(frame);
    this.container.dataset.session = session;
    this.container.dataset.connected = "false";
    this.watchConnection();
  }

  /** Poll until the embedded client has connected (data-connected="true"). */
  async watchConnection() {
    const session = this.session;
    for (let tries = 0; tries < 150 && session === this.session; tries += 1) {
      const status = await this.ask("GET", "");
      if (status?.clients > 0) {
        this.container.dataset.connected = "true";
        return;
      }
      await new Promise((resolve) => setTimeout(resolve, POLL_MS));
    }
  }

  /** Show one grasp (with the object in the hand). */
  show(grasp, object) {
    return this.command("show", { grasp, object: object || null });
  }

  /** Play a sequence grasp by grasp; loop (or the Repeat box) to repeat it. */
  play(grasps, object, loop = false) {
    return this.command("play", { grasps, object: object || null, loop: loop || this.repeat.checked });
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
    this.label.textContent = status ? this.caption(status) : "";
  }
}

/** Where playback is: "grasp 2 of 3" (between grasps: "2 → 3 of 3"). */
export function sequencePosition(status) {
  const count = status.command.grasps.length;
  const at = status.grasp_position;
  if (Number.isInteger(at) || count < 2) return `grasp ${Math.round(at) + 1} of ${count}`;
  return `${Math.floor(at) + 1} → ${Math.floor(at) + 2} of ${count}`;
}
