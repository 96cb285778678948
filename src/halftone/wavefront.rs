//! Raster-scan Floyd–Steinberg on several cores for one plane: a wavefront.
//!
//! Pixel `x` of a row needs the errors of pixels `x - 1 ..= x + 1` of the
//! row above, so a row may run at `x` as soon as the row above has passed
//! `x + 1`; every pixel then sees exactly the errors of the serial pass, and
//! the output is the serial one bit for bit. Work goes out in units of two
//! rows (the serial kernel's pairs), round-robin to the threads; a unit
//! publishes its progress every [`SPAN`] pixels.
//!
//! Hand-written: the dependency pattern is particular to error diffusion
//! (rayon's fork-join has no way to say "row y may start when row y - 1 is
//! two pixels ahead").

use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};

use super::bitplane::BitPlane;
use super::error_diffusion::{Modulation, Scan, diffuse_modulated};
use super::kernel::{ForwardRow, PairRows, forward_span, pair_span};

/// Pixels a unit runs before it tells the unit below: long enough that the
/// handshake costs little, short enough that the unit below starts soon
/// (measured on 2 cores: 256–1024 are within 5 %).
const SPAN: usize = 512;

/// A unit of work: its index and its one or two packed output rows.
type Unit<'a> = (usize, Vec<&'a mut [u8]>);

/// A counter on a cache line of its own, so that polling one unit's
/// progress does not slow the unit writing the next.
#[repr(align(128))]
struct Progress(AtomicUsize);

/// Raster-scan Floyd–Steinberg on `threads` cores at once, bit-identical to
/// [`diffuse`] with [`Scan::Raster`]. `fill_row(y, row)` is called once per
/// row, from the thread that diffuses it.
///
/// A serpentine scan cannot be pipelined this way (each row starts where the
/// previous one ended), so it, one thread, and planes narrower than two
/// spans run serially. Use this for one large plane; several planes are
/// diffused faster side by side, one per core.
pub fn diffuse_wavefront<F: Fn(usize, &mut [u16]) + Sync>(
    width: usize,
    height: usize,
    scan: Scan,
    threads: usize,
    fill_row: F,
) -> BitPlane {
    diffuse_wavefront_modulated(width, height, scan, Modulation::NONE, threads, fill_row)
}

/// [`diffuse_wavefront`] with the threshold modulated, bit-identical to
/// [`diffuse_modulated`].
pub fn diffuse_wavefront_modulated<F: Fn(usize, &mut [u16]) + Sync>(
    width: usize,
    height: usize,
    scan: Scan,
    modulation: Modulation,
    threads: usize,
    fill_row: F,
) -> BitPlane {
    let units = height.div_ceil(2);
    let threads = threads.min(units);
    if scan == Scan::Serpentine || threads < 2 || width < 2 * SPAN {
        return diffuse_modulated(width, height, scan, modulation, fill_row);
    }
    // Unit u reads error row 2u from slot u % slots and writes error row
    // 2u + 2 into slot (u + 1) % slots. That slot last held the row read by
    // unit u + 1 - slots, which had finished before this thread's previous
    // unit (u - threads) could finish: with `threads + 2` slots no slot is
    // overwritten while it is read. Slot 0 starts as the zero row above row 0.
    let slots = threads + 2;
    let errors: Vec<Vec<AtomicI32>> = (0..slots)
        .map(|_| (0..width + 2).map(|_| AtomicI32::new(0)).collect())
        .collect();
    // Pixels of each unit's lower row done (their errors below published).
    let progress: Vec<Progress> = (0..units).map(|_| Progress(AtomicUsize::new(0))).collect();
    let mut out = BitPlane::new(width, height);
    let mut work: Vec<Vec<Unit>> = (0..threads).map(|_| Vec::new()).collect();
    let mut rows = out.rows_mut();
    for u in 0..units {
        let bits: Vec<&mut [u8]> = rows.by_ref().take(2).collect();
        work[u % threads].push((u, bits));
    }
    let (errors, progress, fill_row) = (&errors, &progress, &fill_row);
    let run = move |units_of_thread: Vec<Unit>| {
        let mut upper = vec![0u16; width];
        let mut lower = vec![0u16; width];
        for (u, bits) in units_of_thread {
            let above = &errors[u % slots][..];
            let below = &errors[(u + 1) % slots][..];
            let wait_above = |end: usize| {
                if let Some(unit_above) = u.checked_sub(1) {
                    // The last pixel of the span reads the cell below
                    // pixel `end` of the row above.
                    wait_until(&progress[unit_above].0, (end + 1).min(width));
                }
            };
            let publish = |done: usize| progress[u].0.store(done, Ordering::Release);
            fill_row(2 * u, &mut upper);
            match <[&mut [u8]; 2]>::try_from(bits) {
                Ok(bits) => {
                    fill_row(2 * u + 1, &mut lower);
                    let mut state =
                        PairRows::new([modulation.row(2 * u), modulation.row(2 * u + 1)]);
                    let [bits_upper, bits_lower] = bits;
                    for start in (0..width).step_by(SPAN) {
                        let end = (start + SPAN).min(width);
                        wait_above(end);
                        pair_span(
                            [&upper, &lower],
                            start..end,
                            above,
                            &mut &below[..],
                            [&mut *bits_upper, &mut *bits_lower],
                            &mut state,
                        );
                        publish(PairRows::lower_done(end, width));
                    }
                }
                Err(mut single) => {
                    let bits = single.pop().expect("a unit has a row");
                    let mut state = ForwardRow::new(modulation.row(2 * u));
                    for start in (0..width).step_by(SPAN) {
                        let end = (start + SPAN).min(width);
                        wait_above(end);
                        forward_span(&upper, start..end, above, &mut &below[..], bits, &mut state);
                        publish(end);
                    }
                }
            }
        }
    };
    // The calling thread takes a share itself: a new thread then starts on
    // another core rather than queueing behind it (measured: with all shares
    // on new threads, two of them sometimes shared a core for a whole plane).
    let mut work = work.into_iter();
    let own = work.next().unwrap_or_default();
    std::thread::scope(|scope| {
        for units_of_thread in work {
            scope.spawn(move || run(units_of_thread));
        }
        run(own);
    });
    out
}

/// Spins, then yields, until `counter` reaches `target`.
fn wait_until(counter: &AtomicUsize, target: usize) {
    let mut spins = 0u32;
    while counter.load(Ordering::Acquire) < target {
        if spins < 64 {
            std::hint::spin_loop();
            spins += 1;
        } else {
            std::thread::yield_now();
        }
    }
}
