//! One frame loop per page: a page hands [`run`] its frame, which does the
//! whole frame in order (step, record, update the 3D view, render),
//! and the loop calls it once per animation frame while the page's route is
//! shown. There is no second loop: the 3D view ([`super::view3d::View3d`])
//! and the plots are components the page's frame drives.

use super::{dom, router};
use crate::route::Route;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// What the loop tells a page's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tick {
    /// The page is shown: draw the frame of this animation time [ms].
    Frame(f64),
    /// Another page is shown: do nothing, and forget the last frame's time
    /// so that the next shown frame does not count the time away.
    Away,
}

/// Call `frame` once per animation frame, with [`Tick::Frame`] while
/// `route` is shown and [`Tick::Away`] otherwise, for as long as the page
/// lives.
pub fn run(route: Route, mut frame: impl FnMut(Tick) + 'static) {
    type FrameCallback = Closure<dyn FnMut(f64)>;
    let slot: Rc<RefCell<Option<FrameCallback>>> = Rc::new(RefCell::new(None));
    let slot2 = slot.clone();
    *slot.borrow_mut() = Some(Closure::new(move |time_ms: f64| {
        if router::current() == route {
            frame(Tick::Frame(time_ms));
        } else {
            frame(Tick::Away);
        }
        if let (Some(window), Some(cb)) = (dom::window(), slot2.borrow().as_ref()) {
            let _ = window.request_animation_frame(cb.as_ref().unchecked_ref());
        }
    }));
    if let (Some(window), Some(cb)) = (dom::window(), slot.borrow().as_ref()) {
        let _ = window.request_animation_frame(cb.as_ref().unchecked_ref());
    }
}
