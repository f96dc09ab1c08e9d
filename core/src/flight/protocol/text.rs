//! A UTF-8 text of bounded length in a fixed array: the firmware version in
//! [`super::Report::Version`] and the log lines of [`super::Report::Text`].
//!
//! On the wire it is a postcard `str`: a varint byte length, then the UTF-8
//! bytes. A longer text, or bytes that are not UTF-8, fail to decode.

use core::fmt;

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// UTF-8 text of at most `N` bytes (`N` ≤ 255), stored inline.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct BoundedStr<const N: usize> {
    len: u8,
    bytes: [u8; N],
}

impl<const N: usize> BoundedStr<N> {
    /// The empty text.
    pub const fn empty() -> Self {
        BoundedStr {
            len: 0,
            bytes: [0; N],
        }
    }

    /// `text`, or `None` if it is longer than `N` bytes.
    pub fn new(text: &str) -> Option<Self> {
        let src = text.as_bytes();
        let len = u8::try_from(src.len()).ok()?;
        let mut bytes = [0; N];
        bytes.get_mut(..src.len())?.copy_from_slice(src);
        Some(BoundedStr { len, bytes })
    }

    /// `text` cut to at most `N` bytes at a character boundary.
    pub fn truncated(text: &str) -> Self {
        let mut end = text.len().min(N).min(usize::from(u8::MAX));
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        Self::new(text.get(..end).unwrap_or("")).unwrap_or(Self::empty())
    }

    /// The text.
    pub fn as_str(&self) -> &str {
        let used = self.bytes.get(..usize::from(self.len)).unwrap_or(&[]);
        // Only whole `&str`s are ever stored.
        core::str::from_utf8(used).unwrap_or("")
    }

    /// Length in bytes.
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Whether the text is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl<const N: usize> Default for BoundedStr<N> {
    fn default() -> Self {
        Self::empty()
    }
}

impl<const N: usize> fmt::Debug for BoundedStr<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl<const N: usize> fmt::Display for BoundedStr<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl<const N: usize> Serialize for BoundedStr<N> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

struct BoundedStrVisitor<const N: usize>;

impl<'de, const N: usize> Visitor<'de> for BoundedStrVisitor<N> {
    type Value = BoundedStr<N>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "UTF-8 text of at most {N} bytes")
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        BoundedStr::new(v).ok_or_else(|| E::invalid_length(v.len(), &self))
    }
}

impl<'de, const N: usize> Deserialize<'de> for BoundedStr<N> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_str(BoundedStrVisitor::<N>)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_text_keeps_whole_characters() {
        assert_eq!(BoundedStr::<4>::new("abcd").map(|s| s.len()), Some(4));
        assert!(BoundedStr::<4>::new("abcde").is_none());
        // "é" is two bytes: cutting "abcé" to 4 bytes keeps it whole.
        assert_eq!(BoundedStr::<4>::truncated("abcé").as_str(), "abc");
        assert_eq!(BoundedStr::<5>::truncated("abcé").as_str(), "abcé");
        assert!(BoundedStr::<8>::empty().is_empty());
    }
}
