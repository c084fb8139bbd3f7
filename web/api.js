// REST client for haptic-server's /api/v1. Every error becomes an ApiError carrying
// the RFC 9457 problem (status, detail and the offending `field`), so that the page
// can show it next to the control that produced the value.

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
    this.field = problem.field || '';
  }
}

let token = '';
export function setToken(t) { token = t || ''; }
export function getToken() { return token; }

export async function api(method, path, body) {
  const headers = {};
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  if (token) headers['Authorization'] = `Bearer ${token}`;
  let res;
  try {
    res = await fetch(`/api/v1${path}`, {
      method, headers, body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch (e) {
    throw new ApiError(0, { title: 'Network error', detail: `the server is unreachable (${e.message})` });
  }
  const type = res.headers.get('Content-Type') || '';
  if (!res.ok) {
    let problem = { title: res.statusText, detail: `HTTP ${res.status}` };
    if (type.includes('json')) {
      try { problem = await res.json(); } catch { /* keep the generic problem */ }
    }
    throw new ApiError(res.status, problem);
  }
  if (res.status === 204) return null;
  if (type.includes('json')) return res.json();
  return res.text();
}

export const get = (p) => api('GET', p);
export const post = (p, b) => api('POST', p, b ?? {});
export const patch = (p, b) => api('PATCH', p, b);
export const del = (p) => api('DELETE', p);
