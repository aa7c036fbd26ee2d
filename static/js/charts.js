// The Progress page's figures, drawn as SVG: grouped histograms (Fig. 8), horizontal bars, and
// the Grasp Transition Graph with its groups (Fig. 6).

import { el, svg } from "./ui.js";

const GROUP_COLOURS = { A: "#c8362d", B: "#3f6fd8", C: "#2e9d5b", D: "#8e5cc2", E: "#d28a1e",
  F: "#4aa3b5", "": "#9aa3ad" };

/** Whole-number ticks from 0 to at least max (counts of parent sets). */
function niceTicks(max, count = 5) {
  if (max <= 0) return [0, 1];
  const raw = Math.max(1, max / count);
  const magnitude = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * magnitude).find((s) => s >= raw);
  const ticks = [];
  for (let t = 0; t <= max + step / 2; t += step) ticks.push(Math.round(t / step) * step);
  if (ticks[ticks.length - 1] < max) ticks.push(ticks[ticks.length - 1] + step);
  return ticks;
}

/** Bars over shared bin edges: series [{label, counts, colour}], one group of bars per bin. */
export function histogram({ edges, series, xLabel, yLabel, title }) {
  const width = 560;
  const height = 260;
  const margin = { left: 44, right: 18, top: 10, bottom: 44 };
  const plotW = width - margin.left - margin.right;
  const plotH = height - margin.top - margin.bottom;
  const bins = edges.length - 1;
  const top = Math.max(1, ...series.flatMap((s) => s.counts));
  const ticks = niceTicks(top);
  const yMax = ticks[ticks.length - 1];
  const y = (v) => margin.top + plotH - (v / yMax) * plotH;
  const binW = plotW / bins;
  const barW = Math.max(1, (binW * 0.84) / series.length);
  const summary = series.map((s) => `${s.label}: ${s.counts.join(", ")}`).join("; ");
  const chart = svg("svg", { viewBox: `0 0 ${width} ${height}`, class: "chart", role: "img",
    "aria-label": `${title}. Counts per bin from ${edges[0]} to ${edges[bins]}: ${summary}` },
  svg("title", {}, title));
  const grid = svg("g", { class: "grid" });
  const axis = svg("g", { class: "axis" });
  for (const tick of ticks) {
    grid.append(svg("line", { x1: margin.left, x2: width - margin.right, y1: y(tick), y2: y(tick) }));
    axis.append(svg("text", { x: margin.left - 6, y: y(tick) + 4, "text-anchor": "end" },
      String(tick)));
  }
  const bars = svg("g", { class: "bars" });
  series.forEach((s, k) => {
    s.counts.forEach((count, bin) => {
      if (!count) return;
      const x = margin.left + bin * binW + binW * 0.08 + k * barW;
      bars.append(svg("rect", { x, y: y(count), width: barW, height: y(0) - y(count),
        fill: s.colour, "data-series": s.label, "data-bin": bin },
      svg("title", {}, `${s.label}: ${count} in [${edges[bin]}, ${edges[bin + 1]})`)));
    });
  });
  const labelEvery = Math.ceil(bins / 10);
  for (let i = 0; i <= bins; i += labelEvery) {
    const x = margin.left + i * binW;
    axis.append(svg("line", { x1: x, x2: x, y1: y(0), y2: y(0) + 4 }),
      svg("text", { x, y: y(0) + 16, "text-anchor": "middle" }, String(+edges[i].toFixed(3))));
  }
  axis.append(
    svg("line", { x1: margin.left, x2: width - margin.right, y1: y(0), y2: y(0) }),
    svg("text", { x: margin.left + plotW / 2, y: height - 6, "text-anchor": "middle" }, xLabel),
    svg("text", { x: 12, y: margin.top + plotH / 2, "text-anchor": "middle",
      transform: `rotate(-90 12 ${margin.top + plotH / 2})` }, yLabel));
  chart.append(grid, bars, axis);
  return chart;
}

/** Horizontal bars: rows [{label, value, extra}] (extra: a muted note after the value). */
export function barList(rows, { title, unit }) {
  const max = Math.max(1, ...rows.map((r) => r.value));
  const rowH = 26;
  const width = 560;
  const labelW = 150;
  const chart = svg("svg", { viewBox: `0 0 ${width} ${rows.length * rowH + 6}`, class: "chart",
    role: "img", "aria-label": `${title}: ${rows.map((r) => `${r.label} ${r.value}`).join(", ")}` },
  svg("title", {}, title));
  rows.forEach((row, index) => {
    const y = index * rowH + 4;
    const w = ((width - labelW - 120) * row.value) / max;
    chart.append(
      svg("text", { x: labelW - 8, y: y + 15, "text-anchor": "end" }, row.label),
      svg("rect", { x: labelW, y: y + 3, width: Math.max(w, 1), height: rowH - 10, fill: "#3f6fd8",
        "data-subject": row.label }),
      svg("text", { x: labelW + w + 6, y: y + 15 }, `${row.value} ${unit}${row.extra ?? ""}`));
  });
  return chart;
}

/** The transition graph: nodes at the layout the API gives, coloured by group; focusing or
 * hovering a node lights its edges. */
export function transitionGraph(graph, { grasp }) {
  const size = 560;
  const pad = 22;
  const at = (node) => [pad + node.x * (size - 2 * pad), pad + node.y * (size - 2 * pad)];
  const position = new Map(graph.nodes.map((n) => [n.id, at(n)]));
  const chart = svg("svg", { viewBox: `0 0 ${size} ${size}`, class: "chart graph", role: "group",
    "aria-label": `Grasp transition graph: ${graph.nodes.length} grasps, ${graph.edges.length} `
      + "pairs with a possible transition" });
  const edges = svg("g", { class: "edges" });
  const lines = new Map(graph.nodes.map((n) => [n.id, []]));
  for (const edge of graph.edges) {
    const [x1, y1] = position.get(edge.first);
    const [x2, y2] = position.get(edge.second);
    const easy = edge.forward === "easy" || edge.backward === "easy";
    const line = svg("line", { x1, y1, x2, y2, class: `graph-edge ${easy ? "easy" : "complex"}` });
    edges.append(line);
    lines.get(edge.first).push(line);
    lines.get(edge.second).push(line);
  }
  const nodes = svg("g", { class: "nodes" });
  for (const node of graph.nodes) {
    const [x, y] = position.get(node.id);
    const name = grasp(node.id)?.name ?? node.name;
    const degree = lines.get(node.id).length;
    const group = node.group ? `group ${node.group}` : "not possible with this object";
    const item = svg("g", { class: "graph-node", tabindex: "0", "data-grasp": node.id,
      "data-group": node.group, role: "img",
      "aria-label": `${node.id} ${name}, ${group}, ${degree} neighbours` },
    svg("title", {}, `${node.id} ${name} (${group}, ${degree} neighbours)`),
    svg("circle", { cx: x, cy: y, r: 11, fill: GROUP_COLOURS[node.group] ?? "#666" }),
    svg("text", { x, y: y + 3.5, "text-anchor": "middle" }, String(node.id)));
    const light = (on) => {
      for (const line of edges.children) line.classList.toggle("dim", on);
      for (const line of lines.get(node.id)) {
        line.classList.toggle("lit", on);
        line.classList.remove("dim");
      }
    };
    item.addEventListener("mouseenter", () => light(true));
    item.addEventListener("mouseleave", () => light(false));
    item.addEventListener("focus", () => light(true));
    item.addEventListener("blur", () => light(false));
    nodes.append(item);
  }
  chart.append(edges, nodes);
  return chart;
}

/** The legend of the graph: each group, what the paper says of it, and its grasps. */
export function graphGroups(graph, { grasp }) {
  const meaning = {
    A: "hubs: each connects to grasps of every other group (key grasps for in-hand manipulation)",
  };
  const list = el("dl");
  for (const [label, members] of Object.entries(graph.groups)) {
    const hubs = graph.hubs.length > 0;
    const text = hubs && label === "A" ? meaning.A
      : hubs ? "connected to the other groups only through group A" : "a connected component";
    list.append(
      el("dt", {}, el("span", { style: `background: ${GROUP_COLOURS[label]}` }),
        `Group ${label} (${members.length})`),
      el("dd", { class: "muted" }, text),
      el("dd", {}, members.map((id) => `${id} ${grasp(id)?.name ?? ""}`).join(", ")));
  }
  const out = graph.nodes.filter((n) => !n.group);
  if (out.length) {
    list.append(el("dt", {}, el("span", { style: `background: ${GROUP_COLOURS[""]}` }),
      `Not possible with this object (${out.length})`),
    el("dd", {}, out.map((n) => `${n.id} ${n.name}`).join(", ")));
  }
  list.append(el("dt", {}, "Edges"), el("dd", { class: "muted" },
    "solid: an easy transition at least one way; dashed: complex only"));
  return list;
}
