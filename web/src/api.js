// The service's HTTP API. Every failure becomes an ApiError carrying the problem's
// `code`, `detail`, HTTP status and `field`; nothing is swallowed here.

export class ApiError extends Error {
  constructor({ status = 0, code = 'network_error', title = '', detail = '', field, retry_after_s, method, path }) {
    super(`${code}: ${detail}`);
    this.status = status;
    this.code = code;
    this.title = title;
    this.detail = detail;
    this.field = field;
    this.retry_after_s = retry_after_s;
    this.method = method;
    this.path = path;
  }
}

async function call(method, path, body) {
  const init = { method, headers: { Accept: 'application/json, application/problem+json' } };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    // A string is sent as typed (so the service judges malformed JSON itself).
    init.body = typeof body === 'string' ? body : JSON.stringify(body);
  }
  let res;
  try {
    res = await fetch(path, init);
  } catch (e) {
    throw new ApiError({ code: 'network_error', title: 'Network error', detail: String(e.message || e), method, path });
  }
  const text = await res.text();
  let json = null;
  try {
    json = text ? JSON.parse(text) : null;
  } catch {
    json = null;
  }
  if (!res.ok) {
    if (json && typeof json === 'object' && json.code) {
      throw new ApiError({ ...json, status: res.status, method, path });
    }
    throw new ApiError({
      status: res.status,
      code: `http_${res.status}`,
      title: res.statusText,
      detail: text.slice(0, 500) || '(empty body)',
      method,
      path,
    });
  }
  if (json === null) {
    throw new ApiError({ status: res.status, code: 'bad_response', title: 'Not JSON', detail: text.slice(0, 500), method, path });
  }
  return { status: res.status, body: json };
}

export const api = {
  createScene: (scene) => call('POST', '/v1/scenes', scene),
  scene: (id) => call('GET', `/v1/scenes/${encodeURIComponent(id)}`),
  roadmap: (id, limit) => call('GET', `/v1/scenes/${encodeURIComponent(id)}/roadmap?limit=${limit}`),
  robotModel: (id) => call('GET', `/v1/scenes/${encodeURIComponent(id)}/robot`),
  plan: (req) => call('POST', '/v1/plan', req),
  fk: (robot, joints) => call('POST', '/v1/fk', { robot, joints }),
};
