//! QuadLab in the browser.
