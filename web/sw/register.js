// The page's side of QuadLab's offline site (`cargo xtask dist`): registers
// the service worker (sw.js, beside this file), offers "A new version is
// available — reload" when a new build has been published and installed,
// switches every open tab over together (so no page mixes two builds), and
// says in the footer when the page runs offline. Text only, no markup.
(() => {
  if (!('serviceWorker' in navigator)) return;
  const container = navigator.serviceWorker;
  const version = document.querySelector('meta[name="quadlab-version"]')?.content ?? '';

  const footer = () => document.querySelector('.app-footer');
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

  if (!window.isSecureContext) {
    footerNote('status-offline', 'no offline copy here: it needs https or localhost');
    return;
  }

  function offerReload(worker) {
    if (document.getElementById('app-update')) return;
    const bar = document.createElement('div');
    bar.id = 'app-update';
    bar.className = 'app-update';
    bar.setAttribute('role', 'status');
    const text = document.createElement('span');
    text.textContent = 'A new version is available — ';
    const button = document.createElement('button');
    button.type = 'button';
    button.id = 'app-update-reload';
    button.textContent = 'reload';
    button.addEventListener('click', () => {
      button.disabled = true;
      worker.postMessage({ type: 'quadlab-activate' });
    });
    bar.append(text, button);
    document.body.prepend(bar);
  }

  function watch(registration) {
    if (registration.waiting && container.controller) offerReload(registration.waiting);
    registration.addEventListener('updatefound', () => {
      const worker = registration.installing;
      worker?.addEventListener('statechange', () => {
        // "installed" with a controller: a second build waits for the page.
        if (worker.state === 'installed' && container.controller) offerReload(worker);
      });
    });
  }

  // Whether the server answers: asking for an update fetches sw.js from it
  // (never from a cache), and fails without a network.
  let registration = null;
  async function check() {
    if (!registration) return;
    try {
      await registration.update();
      footerNote('status-offline', '');
    } catch (_) {
      footerNote('status-offline', container.controller
        ? `offline: running from this browser's copy (version ${version})`
        : 'offline');
    }
  }

  // A build taking over (after "reload" in any tab): every tab reloads into it.
  let hadController = Boolean(container.controller);
  container.addEventListener('controllerchange', () => {
    if (hadController) window.location.reload();
    hadController = true;
  });

  container.register('sw.js').then((r) => {
    registration = r;
    watch(r);
    check();
  }).catch((e) => {
    footerNote('status-offline', `no offline copy: ${e.message}`);
  });
  window.addEventListener('online', check);
  window.addEventListener('offline', check);
  document.addEventListener('visibilitychange', () => {
    if (document.visibilityState === 'visible') check();
  });
  setInterval(check, 60_000);
})();
