//! The robust objective over several viewer angles per iteration
//! (`[render] angles_per_iteration`, `robust_share`): the angles whose soft IoU is lowest
//! (the worst quarter) weigh more, so training protects the angles where the illusion fails
//! first instead of only the average one.

/// The weight of each angle given its soft IoU: each of the worst quarter (q = ⌈K/4⌉, ties
/// broken by index) weighs `(1 − r) + r·K/q`, every other `1 − r`, so the weights average 1
/// (r = `robust_share` in [0, 1]). With one angle or `r = 0` every weight is 1.
pub fn robust_weights(iou: &[f32], robust_share: f32, out: &mut Vec<f32>) {
    let k = iou.len();
    out.clear();
    out.resize(k, 1.0);
    if k < 2 || robust_share == 0.0 {
        return;
    }
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| iou[a].total_cmp(&iou[b]).then(a.cmp(&b)));
    let quarter = k.div_ceil(4);
    out.fill(1.0 - robust_share);
    for &a in &order[..quarter] {
        out[a] += robust_share * k as f32 / quarter as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worst_quarter_weighs_more_and_the_weights_average_one() {
        let mut w = Vec::new();
        let iou = [0.9, 0.5, 0.8, 0.95, 0.7, 0.85, 0.6, 0.99];
        robust_weights(&iou, 0.5, &mut w);
        // Eight angles: the quarter is the two lowest (0.5 at 1, 0.6 at 6).
        assert_eq!(w[1], 0.5 + 0.5 * 4.0);
        assert_eq!(w[6], 0.5 + 0.5 * 4.0);
        for i in [0, 2, 3, 4, 5, 7] {
            assert_eq!(w[i], 0.5);
        }
        assert!((w.iter().sum::<f32>() / 8.0 - 1.0).abs() < 1e-6);
        // Only the worst quarter at r = 1; all alike at r = 0 or with one angle.
        robust_weights(&iou, 1.0, &mut w);
        assert_eq!(w.iter().filter(|&&x| x > 0.0).count(), 2);
        robust_weights(&iou, 0.0, &mut w);
        assert!(w.iter().all(|&x| x == 1.0));
        robust_weights(&[0.3], 1.0, &mut w);
        assert_eq!(w, vec![1.0]);
    }

    #[test]
    fn fewer_than_four_angles_still_have_a_worst_one() {
        let mut w = Vec::new();
        robust_weights(&[0.7, 0.4, 0.9], 1.0, &mut w);
        assert_eq!(w, vec![0.0, 3.0, 0.0]);
    }
}
