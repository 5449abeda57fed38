//! Stack high-water mark by painting: fill the free RAM below the stack with a pattern at
//! boot, and after the run find the lowest word the stack overwrote.

/// Pattern painted into unused stack.
const PAINT: u32 = 0xDEAD_C0DE;
/// Bytes left unpainted below the stack pointer at painting time, for painting's own frame.
const GUARD: usize = 256;

extern "C" {
    /// End of .bss/.uninit: the bottom of the free region (cortex-m-rt).
    static __sheap: u32;
    /// Initial stack pointer: the top of RAM (cortex-m-rt).
    static _stack_start: u32;
}

fn bottom() -> usize {
    (&raw const __sheap) as usize
}

fn top() -> usize {
    (&raw const _stack_start) as usize
}

/// Paints from the end of the statics to just below the current stack pointer.
pub fn paint() {
    let end = cortex_m::register::msp::read() as usize - GUARD;
    let mut p = bottom();
    while p < end {
        // SAFETY: [__sheap, msp − GUARD) is RAM that no static owns and the stack has not
        // reached yet (it grows down from _stack_start); nothing else uses it (no heap).
        unsafe { (p as *mut u32).write_volatile(PAINT) };
        p += 4;
    }
}

/// Bytes of stack used so far: from the top of RAM down to the lowest overwritten word.
pub fn high_water() -> u32 {
    let mut p = bottom();
    let top = top();
    // SAFETY: reads of RAM between the statics and the stack top, all word-aligned and mapped.
    while p < top && unsafe { (p as *const u32).read_volatile() } == PAINT {
        p += 4;
    }
    (top - p) as u32
}
