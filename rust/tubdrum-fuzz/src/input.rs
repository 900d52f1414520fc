//! Turning fuzzer bytes into numbers that reach past validation often enough to test what comes
//! after it, and into hostile ones often enough to test validation itself.

/// Values that break numerical code: signed zeros, NaN, infinities, subnormals, the extremes of
/// f64, and values just past the validated ranges (lengths 1e4 m, constants 1e12).
pub const SPECIAL: [f64; 24] = [
    0.0,
    -0.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    f64::MAX,
    f64::MIN,
    f64::EPSILON,
    1e-300,
    1e300,
    -1.0,
    1.0,
    1e4,
    1.0001e4,
    1e12,
    1.0001e12,
    -1e12,
    1e-12,
    0.5,
    90.0,
    -90.0,
];

/// A cursor over the fuzzer's bytes. Past the end every read gives zeros, so any input decodes.
///
/// The first byte sets the input's *hostility*: the chance (in 256ths) that a number is a special
/// or arbitrary value instead of a plausible one, and that a decoder makes a structural mistake
/// (a field missing, two forms mixed). Levels 0, 2, 16 and 96: a quarter of the inputs are
/// plausible machines that reach the analyses, the rest probe validation ever harder.
#[derive(Clone, Debug)]
pub struct Input<'a> {
    data: &'a [u8],
    hostility: u8,
}

impl<'a> Input<'a> {
    /// Reads from `data` (its first byte is the hostility level).
    pub fn new(data: &'a [u8]) -> Self {
        let mut inp = Input { data, hostility: 0 };
        inp.hostility = [0, 2, 16, 96].get(usize::from(inp.byte() % 4)).copied().unwrap_or(0);
        inp
    }

    /// True with probability hostility/256: the decoder should make a mistake here.
    pub fn mistake(&mut self) -> bool {
        self.hostility > 0 && self.byte() < self.hostility
    }

    /// Whether any bytes are left.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The next byte (0 past the end).
    pub fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    /// The next 8 bytes as a little-endian u64 (zero-padded).
    pub fn u64(&mut self) -> u64 {
        let mut v = [0u8; 8];
        for b in &mut v {
            *b = self.byte();
        }
        u64::from_le_bytes(v)
    }

    /// A bool from the low bit of the next byte.
    pub fn flag(&mut self) -> bool {
        self.byte() & 1 == 1
    }

    /// 0 ≤ n ≤ max from the next byte.
    pub fn count(&mut self, max: usize) -> usize {
        usize::from(self.byte()) % (max + 1)
    }

    /// A number meant for a field whose plausible values lie in [lo, hi]: most often a value in
    /// [lo, hi] (16-bit resolution); on a [`Input::mistake`], one of [`SPECIAL`] (three times in
    /// four) or an arbitrary f64 bit pattern.
    pub fn number(&mut self, lo: f64, hi: f64) -> f64 {
        if self.mistake() {
            let tag = self.byte();
            return if tag < 192 {
                SPECIAL.get(usize::from(tag) % SPECIAL.len()).copied().unwrap_or(0.0)
            } else {
                f64::from_bits(self.u64())
            };
        }
        let frac = f64::from(u16::from_le_bytes([self.byte(), self.byte()])) / f64::from(u16::MAX);
        lo + (hi - lo) * frac
    }

    /// Three numbers in [lo, hi] each (see [`Input::number`]).
    pub fn vec3(&mut self, lo: f64, hi: f64) -> [f64; 3] {
        [self.number(lo, hi), self.number(lo, hi), self.number(lo, hi)]
    }

    /// Some(number), or on a mistake None (for fields a form needs).
    pub fn required(&mut self, lo: f64, hi: f64) -> Option<f64> {
        if self.mistake() {
            None
        } else {
            Some(self.number(lo, hi))
        }
    }

    /// Some(number) or None, half and half (for fields with a default).
    pub fn optional(&mut self, lo: f64, hi: f64) -> Option<f64> {
        if self.flag() {
            Some(self.number(lo, hi))
        } else {
            None
        }
    }

    /// On a mistake Some(number) for a field the form must not have, else None.
    pub fn stray(&mut self, lo: f64, hi: f64) -> Option<f64> {
        if self.mistake() {
            Some(self.number(lo, hi))
        } else {
            None
        }
    }

    /// The rest of the bytes as text (invalid UTF-8 replaced).
    pub fn rest_as_text(&mut self) -> String {
        let s = String::from_utf8_lossy(self.data).into_owned();
        self.data = &[];
        s
    }
}

/// A small deterministic generator (xorshift64*) for the stable smoke runs: the same seed gives
/// the same inputs on every machine.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed` (0 is replaced by a fixed odd constant).
    pub fn new(seed: u64) -> Self {
        Rng(if seed == 0 { 0x9E37_79B9_7F4A_7C15 } else { seed })
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// `len` random bytes.
    pub fn bytes(&mut self, len: usize) -> Vec<u8> {
        let mut v = Vec::with_capacity(len + 8);
        while v.len() < len {
            v.extend_from_slice(&self.next_u64().to_le_bytes());
        }
        v.truncate(len);
        v
    }
}
