// The lab's grasps and objects, loaded once per page.

import { api } from "./api.js";

let loading = null;

/** {grasps, grasp(id), objects, object(id)} from GET /grasps and /objects. */
export function loadCatalog() {
  loading ??= Promise.all([api.get("/grasps"), api.get("/objects")]).then(([grasps, objects]) => {
    const grasp = new Map(grasps.map((g) => [g.id, g]));
    const object = new Map(objects.map((o) => [o.id, o]));
    return { grasps, objects, grasp: (id) => grasp.get(id), object: (id) => object.get(id) };
  });
  return loading;
}

/** URL of a grasp's thumbnail, optionally holding an object. */
export function thumbnailUrl(graspId, objectId) {
  const query = objectId ? `?object=${encodeURIComponent(objectId)}` : "";
  return `/api/v1/grasps/${graspId}/thumbnail.png${query}`;
}

/** Fill a <select> with the objects (and an optional first choice). */
export function objectOptions(select, objects, first) {
  select.replaceChildren();
  if (first) select.append(new Option(first.label, first.value));
  for (const item of objects) select.append(new Option(item.name, item.id));
}

/** Fill a <select> with the 33 grasps as "22 Tripod". */
export function graspOptions(select, grasps) {
  select.replaceChildren(...grasps.map((g) => new Option(`${g.id} ${g.name}`, g.id)));
}
