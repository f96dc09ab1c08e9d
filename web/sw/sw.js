// QuadLab's service worker, written into a published site by
// `cargo xtask dist` (xtask/src/dist.rs fills in the version and the file
// list). It keeps one build of the site in one cache named after that
// build's version, answers every request of the site from it (so the lab
// works offline after the first visit), and never answers from two builds:
// a new build installs into its own cache and waits until the page asks it
// to take over (the "reload" of sw-register.js), then deletes the old one.
const VERSION = '__QUADLAB_VERSION__';
const FILES = __QUADLAB_FILES__;
const CACHE = 'quadlab-' + VERSION;

const scope = () => self.registration.scope;

self.addEventListener('install', (event) => {
  event.waitUntil((async () => {
    const cache = await caches.open(CACHE);
    // `cache: 'reload'`: the files of this build from the server, never a
    // copy an HTTP cache kept from an earlier one.
    await cache.addAll(FILES.map((f) => new Request(new URL(f, scope()), { cache: 'reload' })));
  })());
});

self.addEventListener('activate', (event) => {
  event.waitUntil((async () => {
    for (const name of await caches.keys()) {
      if (name.startsWith('quadlab-') && name !== CACHE) await caches.delete(name);
    }
  })());
});

self.addEventListener('message', (event) => {
  const data = event.data ?? {};
  if (data.type === 'quadlab-activate') self.skipWaiting();
  if (data.type === 'quadlab-version' && event.source) {
    event.source.postMessage({ type: 'quadlab-version', version: VERSION });
  }
});

self.addEventListener('fetch', (event) => {
  const request = event.request;
  if (request.method !== 'GET') return;
  const url = new URL(request.url);
  if (url.origin !== self.location.origin || !url.href.startsWith(scope())) return;
  event.respondWith((async () => {
    const cache = await caches.open(CACHE);
    url.hash = '';
    // The site's own folder address is its index.html.
    if (url.href === scope()) url.href = new URL('./index.html', scope()).href;
    const hit = await cache.match(url.href);
    if (hit) return hit;
    // Not part of this build (nothing the app loads): the network, if any.
    return fetch(request);
  })());
});
