// The studio's HTTP API (docs/design.md §13). The page holds the token in an HttpOnly cookie,
// which every same-origin request and websocket carries.

export class ApiError extends Error {
  constructor(status, detail, body) {
    super(detail);
    this.status = status;
    this.body = body;
  }
}

async function request(method, url, body) {
  const init = {method, credentials: "same-origin", headers: {}};
  if (body !== undefined) {
    init.headers["content-type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  const res = await fetch(url, init);
  if (!res.ok) {
    let detail = res.statusText;
    let data = null;
    try {
      data = await res.json();
      detail = typeof data.detail === "string" ? data.detail : JSON.stringify(data.detail);
    } catch {
      // not JSON: keep the status text
    }
    throw new ApiError(res.status, detail, data);
  }
  return res;
}

const json = async (method, url, body) => (await request(method, url, body)).json();
const q = (params) => {
  const s = new URLSearchParams(Object.entries(params).filter(([, v]) => v !== null && v !== undefined));
  return s.toString() ? `?${s}` : "";
};
const treeUrl = (path) => `/api/trees/${path.split("/").map(encodeURIComponent).join("/")}`;

export const api = {
  palette: () => json("GET", "/api/palette"),
  model: () => json("GET", "/api/palette/model"),
  options: () => json("GET", "/api/options"),
  scenes: () => json("GET", "/api/scenes"),
  templates: (scene) => json("GET", `/api/templates${q({scene})}`),
  check: (xml, file, scene) => json("POST", "/api/check", {xml, file, scene}),
  async map(xml, scene) {
    const res = await request("POST", "/api/map", {xml, scene});
    return res.blob();
  },
  trees: () => json("GET", "/api/trees"),
  readTree: (path, scene) => json("GET", `${treeUrl(path)}${q({scene})}`),
  saveTree: (path, xml, scene) => json("PUT", `${treeUrl(path)}${q({scene})}`, {xml}),
  createRun: (body) => json("POST", "/api/runs", body),
  runSocket: (id) => new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/api/runs/${id}`),
};
