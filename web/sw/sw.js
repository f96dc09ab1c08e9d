// QuadLab's service worker, written into a published site by
// `cargo xtask dist` (xtask/src/dist.rs fills in the version and the file
// list with each file's SHA-256). It keeps one build of the site in one
// cache named after the site's address and that build's version, answers
// the site's requests from it (so the lab works offline after the first
// visit), and never answers from two builds:
// - it installs only if every file the server sends has this build's
//   SHA-256 (a half-finished upload, or a server already holding the next
//   build, makes the install fail; the page retries later);
// - a page of this build asking for a file that is not in it (another
//   build's) gets a 404 from here, not the network's copy;
// - a second build installs into its own cache and waits until a page asks
//   it to take over (the "reload" of sw-register.js), then deletes the
//   old cache of this site only (another QuadLab course on the same host
//   keeps its own).
const VERSION = '__QUADLAB_VERSION__';
/** [path relative to the site, SHA-256 in hex] of every file of the build. */
const FILES = __QUADLAB_FILES__;

const SCOPE = self.registration.scope;
const PREFIX = 'quadlab ' + SCOPE + ' ';
const CACHE = PREFIX + VERSION;
/** This build's files: absolute address (no query, no fragment) → SHA-256. */
const SHA256 = new Map(FILES.map(([file, sha]) => [new URL(file, SCOPE).href, sha]));

/** The cache key of a request's address: no fragment, no query (static
 * files), and a folder's address is its index.html. */
function keyOf(address) {
  const url = new URL(address);
  url.hash = '';
  url.search = '';
  if (url.pathname.endsWith('/')) url.pathname += 'index.html';
  return url.href;
}

async function sha256Hex(response) {
  const digest = await crypto.subtle.digest('SHA-256', await response.arrayBuffer());
  return Array.from(new Uint8Array(digest), (b) => b.toString(16).padStart(2, '0')).join('');
}

/** `href` from the server, if what it sends now is this build's file. */
async function fetchVerified(href) {
  // `cache: 'reload'`: from the server, never an HTTP cache's older copy.
  const response = await fetch(href, { cache: 'reload' });
  if (!response.ok) throw new Error(`${href}: HTTP ${response.status}`);
  if ((await sha256Hex(response.clone())) !== SHA256.get(href)) {
    throw new Error(`${href} on the server is not version ${VERSION}'s (a new upload under way?)`);
  }
  return response;
}

/** Tell this site's pages (text only; sw-register.js shows it). */
async function tell(message) {
  for (const client of await self.clients.matchAll({ includeUncontrolled: true, type: 'window' })) {
    client.postMessage(message);
  }
}

self.addEventListener('install', (event) => {
  event.waitUntil((async () => {
    const cache = await caches.open(CACHE);
    try {
      // One at a time: the largest files are a few MB, and a failure stops
      // the rest.
      for (const href of SHA256.keys()) {
        await cache.put(href, await fetchVerified(href));
      }
    } catch (e) {
      await caches.delete(CACHE);
      await tell({ type: 'quadlab-install-failed', version: VERSION, reason: String(e.message ?? e) });
      throw e;
    }
  })());
});

self.addEventListener('activate', (event) => {
  event.waitUntil((async () => {
    for (const name of await caches.keys()) {
      if (name.startsWith(PREFIX) && name !== CACHE) await caches.delete(name);
    }
    // The first visit's page (and any other open page of the site) from
    // now on: offline too without a reload. A page of another build that
    // this takes over sees the version differ and offers the reload.
    await self.clients.claim();
  })());
});

self.addEventListener('message', (event) => {
  const data = event.data ?? {};
  if (data.type === 'quadlab-activate') self.skipWaiting();
  if (data.type === 'quadlab-version') {
    const reply = { type: 'quadlab-version', version: VERSION };
    if (event.ports[0]) event.ports[0].postMessage(reply);
    else event.source?.postMessage(reply);
  }
});

self.addEventListener('fetch', (event) => {
  const request = event.request;
  if (request.method !== 'GET' || !request.url.startsWith(SCOPE)) return;
  const key = keyOf(request.url);
  // The page's look at what the server publishes now (sw-register.js).
  if (key === new URL('sw.js', SCOPE).href) return;
  if (!SHA256.has(key)) {
    // Another page in the site's folder (not QuadLab's): the network.
    if (request.mode === 'navigate') return;
    event.respondWith(new Response(`not a file of QuadLab version ${VERSION}\n`, {
      status: 404,
      headers: { 'Content-Type': 'text/plain; charset=utf-8' },
    }));
    return;
  }
  event.respondWith((async () => {
    const cache = await caches.open(CACHE);
    const hit = await cache.match(key);
    if (hit) return hit;
    // The browser dropped the copy: the server's, only if still this build's.
    try {
      const response = await fetchVerified(key);
      await cache.put(key, response.clone());
      return response;
    } catch (e) {
      return new Response(`QuadLab version ${VERSION}: ${e.message}; reload the page\n`, {
        status: 503,
        headers: { 'Content-Type': 'text/plain; charset=utf-8' },
      });
    }
  })());
});
