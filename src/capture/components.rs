//! Connected components of a binary mask (4-neighbourhood), by flood fill:
//! what finding registration marks and finding a colour checker share.
//!
//! Hand-written: a stack-based flood fill is a dozen lines; the image
//! crates' labelling works on their own image types, not on a mask slice.

/// Calls `each` with the pixel indices (row-major, `w` wide) of every
/// 4-connected component of the `true` pixels of `mask` (`w × h`), in the
/// order of each component's first pixel; the slice is reused between calls.
pub fn for_each_component(mask: &[bool], w: usize, h: usize, mut each: impl FnMut(&[usize])) {
    debug_assert_eq!(mask.len(), w * h);
    let mut seen = vec![false; mask.len()];
    let (mut stack, mut component) = (Vec::new(), Vec::new());
    for start in 0..mask.len() {
        if !mask[start] || seen[start] {
            continue;
        }
        component.clear();
        seen[start] = true;
        stack.push(start);
        while let Some(i) = stack.pop() {
            component.push(i);
            let (x, y) = (i % w, i / w);
            let mut visit = |j: usize| {
                if mask[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            };
            if x > 0 {
                visit(i - 1);
            }
            if x + 1 < w {
                visit(i + 1);
            }
            if y > 0 {
                visit(i - w);
            }
            if y + 1 < h {
                visit(i + w);
            }
        }
        each(&component);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_each_four_connected_region_once() {
        // Two regions; the diagonal touch does not join them.
        let m = [
            true, true, false, false, //
            false, true, false, false, //
            false, false, true, true, //
        ];
        let mut sizes = Vec::new();
        for_each_component(&m, 4, 3, |c| sizes.push(c.len()));
        assert_eq!(sizes, vec![3, 2]);
    }
}
