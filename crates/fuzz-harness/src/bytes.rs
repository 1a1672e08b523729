//! A reader of fuzz input: numbers and slices taken from the front of the bytes.

/// Takes values from the front of a fuzz input; once the input runs out, every value is zero.
#[derive(Debug, Clone)]
pub struct Bytes<'a> {
    rest: &'a [u8],
}

impl<'a> Bytes<'a> {
    /// A reader of `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { rest: data }
    }

    /// The next byte.
    pub fn u8(&mut self) -> u8 {
        match self.rest.split_first() {
            Some((&b, rest)) => {
                self.rest = rest;
                b
            }
            None => 0,
        }
    }

    /// The next two bytes, little-endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    /// The next eight bytes, little-endian.
    pub fn u64(&mut self) -> u64 {
        let mut b = [0; 8];
        for x in &mut b {
            *x = self.u8();
        }
        u64::from_le_bytes(b)
    }

    /// The next `n` bytes, or what is left.
    pub fn take(&mut self, n: usize) -> &'a [u8] {
        let (head, rest) = self.rest.split_at(n.min(self.rest.len()));
        self.rest = rest;
        head
    }

    /// A part prefixed by its length in two bytes: how [`pack`] packs the first of two files.
    pub fn part(&mut self) -> &'a [u8] {
        let n = self.u16() as usize;
        self.take(n)
    }

    /// Everything left.
    pub fn rest(&mut self) -> &'a [u8] {
        std::mem::take(&mut self.rest)
    }

    /// Whether anything is left.
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }
}

/// Two files packed as one input: the first prefixed by its length (two bytes,
/// little-endian, so at most 65,535 bytes), then the second.
pub fn pack(first: &[u8], second: &[u8]) -> Vec<u8> {
    let n = u16::try_from(first.len()).expect("a first part of at most 65,535 bytes");
    let mut out = n.to_le_bytes().to_vec();
    out.extend_from_slice(first);
    out.extend_from_slice(second);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_files_split_back() {
        let packed = pack(b"{\"a\": 1}", b"\x00\x01\x02");
        let mut b = Bytes::new(&packed);
        assert_eq!(
            (b.part(), b.rest()),
            (&b"{\"a\": 1}"[..], &b"\x00\x01\x02"[..])
        );
        let mut b = Bytes::new(&[5]);
        assert_eq!((b.part(), b.rest()), (&b""[..], &b""[..]));
        let mut b = Bytes::new(&[1, 2, 3]);
        assert_eq!(b.u16(), 0x0201);
        assert_eq!(b.u64(), 3);
        assert!(b.is_empty());
    }
}
