// Loads the Lessons page's wasm module (trunk `data-type="worker"`, built by
// wasm-bindgen `--target no-modules`, which defines the global
// `wasm_bindgen`) into this page, instantiates it and resolves to its
// exports. Safe to call again after a failure: a script already run is not
// fetched twice, and wasm-bindgen's init retries a failed fetch.
export function quadlab_load_lessons(script_url, wasm_url) {
    const init = () => wasm_bindgen({ module_or_path: wasm_url }).then(() => wasm_bindgen);
    if (typeof wasm_bindgen === 'function') {
        return init();
    }
    return new Promise((resolve, reject) => {
        const script = document.createElement('script');
        script.src = script_url;
        script.onload = () => {
            if (typeof wasm_bindgen === 'function') {
                resolve(init());
            } else {
                reject(new Error(script_url + ' did not define the lessons module'));
            }
        };
        script.onerror = () => {
            script.remove();
            reject(new Error('could not fetch ' + script_url));
        };
        document.head.appendChild(script);
    });
}
