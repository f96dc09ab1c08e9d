// The page's side of QuadLab's offline site (`cargo xtask dist`): registers
// the service worker (sw.js, beside this file), offers "A new version is
// available — reload" when a new build has been published and installed,
// switches every open tab over together (so no page mixes two builds), and
// says in the footer when the page runs offline. Text only, no markup.
(() => {
  const version = document.querySelector('meta[name="quadlab-version"]')?.content ?? '';

  const footer = () => document.querySelector('.app-footer');
  /** The footer's note `id` (a polite live region), or none if `text` is empty. */
  function footerNote(id, text) {
    let note = document.getElementById(id);
    if (!text) {
      note?.remove();
      return;
    }
    if (!note) {
      note = document.createElement('span');
      note.id = id;
      note.setAttribute('role', 'status');
      footer()?.append(note);
    }
    note.textContent = ' · ' + text;
  }

  if (!('serviceWorker' in navigator)) {
    footerNote('status-offline', 'this browser keeps no offline copy');
    return;
  }
  if (!window.isSecureContext) {
    footerNote('status-offline', 'no offline copy here: it needs https or localhost');
    return;
  }
  const container = navigator.serviceWorker;

  /** The build a worker serves (its answer, or null after 5 s). */
  function workerVersion(worker) {
    return new Promise((resolve) => {
      const channel = new MessageChannel();
      const timer = setTimeout(() => resolve(null), 5000);
      channel.port1.onmessage = (e) => {
        clearTimeout(timer);
        resolve(e.data?.version ?? null);
      };
      worker.postMessage({ type: 'quadlab-version' }, [channel.port2]);
    });
  }

  let registration = null;
  let switching = false;
  /** The bar "A new version is available — reload": a real button. Its
   * click lets the waiting build take over (every tab then reloads into
   * it), or, with none waiting, reloads this tab. */
  function offerReload() {
    if (document.getElementById('app-update')) return;
    footerNote('status-update', '');
    const bar = document.createElement('div');
    bar.id = 'app-update';
    bar.className = 'app-update';
    const text = document.createElement('span');
    text.setAttribute('role', 'status');
    const button = document.createElement('button');
    button.type = 'button';
    button.id = 'app-update-reload';
    button.textContent = 'reload';
    button.addEventListener('click', () => {
      button.disabled = true;
      switching = true;
      text.textContent = 'Switching to the new version… ';
      const waiting = registration?.waiting;
      if (waiting) waiting.postMessage({ type: 'quadlab-activate' });
      else window.location.reload();
    });
    bar.append(text, button);
    // After the skip link: the first thing of the page a keyboard reaches.
    const skip = document.querySelector('.skip-link');
    if (skip) skip.after(bar);
    else document.body.prepend(bar);
    // Filled in after insertion, so that screen readers announce it.
    text.textContent = 'A new version is available — ';
  }

  /** Offer the reload if `worker` (installed, waiting) is another build. */
  async function offerIfOther(worker) {
    const other = await workerVersion(worker);
    if (other !== null && other !== version) offerReload();
  }

  function watch(r) {
    const follow = (worker) => worker?.addEventListener('statechange', () => {
      if (worker.state === 'installed' && r.active) offerIfOther(worker);
    });
    if (r.waiting) offerIfOther(r.waiting);
    // An install the browser started itself before this script ran (it
    // looks for a new sw.js after each navigation), or a later one.
    follow(r.installing);
    r.addEventListener('updatefound', () => follow(r.installing));
  }

  // What the server publishes now: the version in its sw.js (fetched past
  // the worker and any HTTP cache), or null when it does not answer.
  // registration.update() alone does not tell: in Chromium its promise
  // stayed pending offline for over 30 s after a reload.
  async function published() {
    try {
      const response = await fetch('sw.js', { cache: 'no-store' });
      const text = await response.text();
      return /const VERSION = '([0-9a-f]+)'/.exec(text)?.[1] ?? '';
    } catch (_) {
      return null;
    }
  }
  async function check() {
    const current = await published();
    if (current === null) {
      footerNote('status-offline', container.controller
        ? `offline: running from this browser's copy (version ${version})`
        : 'offline');
      return;
    }
    footerNote('status-offline', '');
    // Another build: the worker installs it, and `watch` offers it.
    if (current !== version) fetchUpdate();
  }

  /** Ask the browser to install the server's sw.js, again every 5 s until
   * it does (2 min at most): in Chromium an update() asked for soon after
   * a reload stayed pending (measured: over 20 s) until asked once more. */
  let updating = false;
  async function fetchUpdate() {
    if (!registration || updating) return;
    updating = true;
    const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));
    for (let i = 0; i < 24 && !registration.installing && !registration.waiting; i++) {
      await Promise.all([Promise.race([registration.update().catch(() => {}), sleep(5000)]), sleep(1000)]);
    }
    updating = false;
  }

  // A build taking over: after "reload" in any tab, every tab reloads into
  // it. The first build to install takes over the page that installed it
  // (no reload needed); if that is not this page's build, offer the reload.
  let hadController = Boolean(container.controller);
  container.addEventListener('controllerchange', async () => {
    if (hadController || switching) {
      window.location.reload();
      return;
    }
    hadController = true;
    const served = await workerVersion(container.controller);
    if (served !== null && served !== version) offerReload();
  });
  // A build the worker could not keep (it tries again at the next check).
  container.addEventListener('message', (e) => {
    if (e.data?.type !== 'quadlab-install-failed') return;
    footerNote('status-update', e.data.version === version
      ? `no offline copy yet: ${e.data.reason}`
      : `version ${e.data.version} could not be kept offline yet: ${e.data.reason}`);
  });
  container.startMessages?.();

  function use(r) {
    if (!r || registration) return;
    registration = r;
    watch(r);
    check();
  }
  // An earlier visit's registration at once: register() may wait, offline,
  // for the browser's own look for a new sw.js (measured in Chromium: it
  // did not settle within 30 s). The first visit's comes from register().
  container.getRegistration().then(use, () => {});
  container.register('sw.js').then(use).catch((e) => {
    if (!registration) footerNote('status-offline', `no offline copy: ${e.message}`);
  });
  window.addEventListener('online', check);
  window.addEventListener('offline', check);
  document.addEventListener('visibilitychange', () => {
    if (document.visibilityState === 'visible') check();
  });
  setInterval(check, 60_000);
})();
