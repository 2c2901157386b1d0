//! A dense network evaluated in f64 with buffers allocated once: [`Mlp::forward`]
//! allocates nothing, indexes nothing (every loop is a zip over exactly sized slices)
//! and cannot panic.
//!
//! The hidden layers' tanh is [`tanh`], a branch-free evaluation within 4e-16 of the
//! standard library's (absolute), about twice as fast, which halves the [64, 64]
//! tanh policy's evaluation time (most of it was spent in `f64::tanh`).

use super::manifest::Activation;
use crate::error::{CoreError, CoreResult};

impl Activation {
    /// The activation of `x` (NaN stays NaN, as in PyTorch).
    #[inline]
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Activation::Tanh => tanh(x),
            Activation::Relu => {
                if x < 0.0 {
                    0.0
                } else {
                    x
                }
            }
            Activation::Identity => x,
        }
    }
}

/// One dense layer `y = act(W x + b)`, W row-major [out][in].
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    weight: Vec<f64>,
    bias: Vec<f64>,
    in_features: usize,
    activation: Activation,
}

impl Dense {
    /// A layer from W (row-major, `out_features * in_features` values) and b
    /// (`out_features`); the error's field is `"weight"` or `"bias"`.
    pub fn new(weight: Vec<f64>, bias: Vec<f64>, in_features: usize, activation: Activation) -> CoreResult<Self> {
        if in_features == 0 || bias.is_empty() {
            return Err(CoreError::config(
                "weight",
                "a layer needs at least one input and one output",
            ));
        }
        if weight.len() != bias.len() * in_features {
            return Err(CoreError::config(
                "weight",
                format!(
                    "{} values for {} outputs x {} inputs",
                    weight.len(),
                    bias.len(),
                    in_features
                ),
            ));
        }
        if let Some(field) = [("weight", &weight), ("bias", &bias)]
            .into_iter()
            .find_map(|(name, v)| v.iter().any(|x| !x.is_finite()).then_some(name))
        {
            return Err(CoreError::config(field, "holds a NaN or infinite value"));
        }
        Ok(Self {
            weight,
            bias,
            in_features,
            activation,
        })
    }

    /// Input length.
    pub fn in_features(&self) -> usize {
        self.in_features
    }

    /// Output length.
    pub fn out_features(&self) -> usize {
        self.bias.len()
    }

    /// The activation after the layer.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// `out = act(W x + b)`; `x` and `out` have the layer's lengths. The activation is a
    /// second pass over `out`, which the compiler vectorizes.
    #[inline]
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        for ((y, row), b) in out
            .iter_mut()
            .zip(self.weight.chunks_exact(self.in_features))
            .zip(&self.bias)
        {
            *y = b + dot(row, x);
        }
        let activation = self.activation;
        for y in out.iter_mut() {
            *y = activation.apply(*y);
        }
    }
}

/// 1.5 * 2^52: adding it to a float of magnitude below 2^51 rounds it to an integer,
/// held in the low bits of the sum.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// tanh(x), within 4e-16 of `f64::tanh` (absolute) for every x; NaN stays NaN, +-inf
/// gives +-1 and -0 gives -0. Branch-free: tanh|x| = (1 - e) / (1 + e) with
/// e = exp(-2 min(|x|, 20)) (tanh 20 is 1 in f64), exp by range reduction to
/// r in [-ln 2 / 2, ln 2 / 2] (Cody-Waite split of ln 2), a degree-13 Taylor polynomial
/// (truncation below 1e-17) and the power of two assembled from the rounded exponent's bits.
#[inline]
pub fn tanh(x: f64) -> f64 {
    // ln 2 = LN2_HI + LN2_LO, LN2_HI with its low 21 bits zero so k * LN2_HI is exact (fdlibm's split).
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // 1 / n! for n = 13 down to 0, Horner's order.
    const C: [f64; 14] = [
        1.0 / 6_227_020_800.0,
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ];
    let y = -2.0 * x.abs().min(20.0); // in [-40, 0]; NaN becomes -40 here and is restored below
    let shifted = y * std::f64::consts::LOG2_E + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC; // round(y / ln 2), in [-58, 0]
    let r = (y - k * LN2_HI) - k * LN2_LO;
    let p = C.iter().fold(0.0, |p, c| p * r + c);
    // 2^k: the rounded exponent sits in the low bits of `shifted` (two's complement).
    let k_bits = shifted.to_bits().wrapping_sub(ROUND_MAGIC.to_bits());
    let e = p * f64::from_bits(k_bits.wrapping_add(1023) << 52);
    let t = ((1.0 - e) / (1.0 + e)).copysign(x);
    if x.is_nan() {
        x
    } else {
        t
    }
}

/// `w . x` over equal lengths, in four interleaved partial sums (which the compiler
/// keeps in vector registers).
#[inline]
fn dot(w: &[f64], x: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (wc, xc) = (w.chunks_exact(4), x.chunks_exact(4));
    let tail: f64 = wc.remainder().iter().zip(xc.remainder()).map(|(a, b)| a * b).sum();
    for (a, b) in wc.zip(xc) {
        for ((s, p), q) in acc.iter_mut().zip(a).zip(b) {
            *s += p * q;
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// A chain of dense layers with its input and per-layer output buffers.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    layers: Vec<Dense>,
    input: Vec<f64>,
    outputs: Vec<Vec<f64>>,
}

impl Mlp {
    /// The network of `layers`, input first; each layer's input length must be the
    /// previous one's output length (the error's field is `layers[i]`).
    pub fn new(layers: Vec<Dense>) -> CoreResult<Self> {
        let Some(first) = layers.first() else {
            return Err(CoreError::config("layers", "a network needs at least one layer"));
        };
        let input = vec![0.0; first.in_features()];
        for (i, pair) in layers.windows(2).enumerate() {
            if let [a, b] = pair {
                if a.out_features() != b.in_features() {
                    return Err(CoreError::config(
                        format!("layers[{}]", i + 1),
                        format!(
                            "takes {} inputs but layers[{i}] has {} outputs",
                            b.in_features(),
                            a.out_features()
                        ),
                    ));
                }
            }
        }
        let outputs = layers.iter().map(|l| vec![0.0; l.out_features()]).collect();
        Ok(Self { layers, input, outputs })
    }

    /// Input length.
    pub fn input_dim(&self) -> usize {
        self.input.len()
    }

    /// Output length.
    pub fn output_dim(&self) -> usize {
        self.layers.last().map_or(0, Dense::out_features)
    }

    /// The layers, input first.
    pub fn layers(&self) -> &[Dense] {
        &self.layers
    }

    /// The input buffer that [`Mlp::forward`] reads.
    pub fn input_mut(&mut self) -> &mut [f64] {
        &mut self.input
    }

    /// Evaluates the network on the input buffer; returns the output.
    pub fn forward(&mut self) -> &[f64] {
        let mut x: &[f64] = &self.input;
        for (layer, out) in self.layers.iter().zip(self.outputs.iter_mut()) {
            layer.apply(x, out);
            x = out;
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer(w: &[f64], b: &[f64], act: Activation) -> Dense {
        Dense::new(w.to_vec(), b.to_vec(), w.len() / b.len(), act).unwrap()
    }

    #[test]
    fn a_hand_computed_network() {
        // 2 -> 3 (relu) -> 1 (tanh)
        let mut mlp = Mlp::new(vec![
            layer(&[1.0, 2.0, -1.0, 0.5, 0.0, -3.0], &[0.1, -0.2, 0.3], Activation::Relu),
            layer(&[0.5, -0.25, 2.0], &[0.05], Activation::Tanh),
        ])
        .unwrap();
        mlp.input_mut().copy_from_slice(&[0.3, -0.4]);
        let h = [
            (0.1f64 + 0.3 - 0.8).max(0.0),
            (-0.2f64 - 0.3 - 0.2).max(0.0),
            (0.3f64 + 1.2).max(0.0),
        ];
        let y = (0.05 + 0.5 * h[0] - 0.25 * h[1] + 2.0 * h[2]).tanh();
        let out = mlp.forward();
        assert_eq!(out.len(), 1);
        approx::assert_abs_diff_eq!(out[0], y, epsilon = 1e-15);
    }

    #[test]
    fn the_dot_product_covers_every_length() {
        for n in 1..=11 {
            let w: Vec<f64> = (0..n).map(|i| f64::from(i) * 0.5 - 1.0).collect();
            let x: Vec<f64> = (0..n).map(|i| f64::from(i * i) * 0.1).collect();
            let expected: f64 = w.iter().zip(&x).map(|(a, b)| a * b).sum();
            approx::assert_relative_eq!(dot(&w, &x), expected, max_relative = 1e-14);
        }
    }

    #[test]
    fn tanh_is_within_4e_16_of_the_standard_library() {
        let mut worst: f64 = 0.0;
        let mut x = -45.0;
        while x < 45.0 {
            worst = worst.max((tanh(x) - x.tanh()).abs());
            x += 3.7e-5;
        }
        for x in [
            0.0,
            1e-300,
            5e-324,
            1e-12,
            1e-8,
            0.346,
            0.347,
            19.999,
            20.0,
            20.001,
            700.0,
            f64::MAX,
        ] {
            for x in [x, -x] {
                worst = worst.max((tanh(x) - x.tanh()).abs());
            }
        }
        assert!(worst <= 4e-16, "{worst:e}");
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert!(tanh(-0.0).is_sign_negative() && tanh(-0.0) == 0.0);
        assert!(tanh(f64::NAN).is_nan());
    }

    #[test]
    fn activations_keep_nan() {
        for act in [Activation::Tanh, Activation::Relu, Activation::Identity] {
            assert!(act.apply(f64::NAN).is_nan());
        }
        assert_eq!(Activation::Relu.apply(-2.0), 0.0);
        assert_eq!(Activation::Relu.apply(2.0), 2.0);
    }

    #[test]
    fn bad_layers_are_rejected_with_the_field() {
        let err = Dense::new(vec![1.0; 5], vec![0.0; 2], 3, Activation::Tanh).unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "weight"));
        let err = Dense::new(vec![f64::NAN; 6], vec![0.0; 2], 3, Activation::Tanh).unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "weight"));
        let err = Mlp::new(vec![
            layer(&[1.0; 6], &[0.0; 3], Activation::Tanh),
            layer(&[1.0; 4], &[0.0; 2], Activation::Identity),
        ])
        .unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "layers[1]"));
        assert!(Mlp::new(vec![]).is_err());
    }
}
