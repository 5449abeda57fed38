//! Memory use from the firmware's ELF section headers (ELF32, little-endian, as the Arm
//! toolchain writes it): no binutils needed.

use crate::error::ElfError;

/// Section flag: occupies memory at run time.
const SHF_ALLOC: u32 = 0x2;
/// Section flag: writable at run time.
const SHF_WRITE: u32 = 0x1;
/// Section type: no bytes in the file (.bss, .uninit).
const SHT_NOBITS: u32 = 8;

/// What the image occupies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sizes {
    /// Read-only allocated sections (vector table, .text, .rodata) plus the initial values
    /// of .data, which are stored in flash too.
    pub flash: u64,
    /// Writable allocated sections (.data, .bss, .uninit).
    pub static_ram: u64,
}

/// Sizes of the ELF image `bytes`, or why it is not one this reads.
pub fn sizes(bytes: &[u8]) -> Result<Sizes, ElfError> {
    if bytes.len() < 52 || &bytes[..4] != b"\x7fELF" || bytes[4] != 1 || bytes[5] != 1 {
        return Err(ElfError::NotElf32Le);
    }
    let shoff = u32_at(bytes, 0x20)? as usize;
    let shentsize = u16_at(bytes, 0x2e)? as usize;
    let shnum = u16_at(bytes, 0x30)? as usize;
    let mut s = Sizes::default();
    for i in 0..shnum {
        let h = shoff + i * shentsize;
        let (kind, flags, size) = (
            u32_at(bytes, h + 4)?,
            u32_at(bytes, h + 8)?,
            u32_at(bytes, h + 20)?,
        );
        add_section(&mut s, kind, flags, u64::from(size));
    }
    Ok(s)
}

fn add_section(s: &mut Sizes, kind: u32, flags: u32, size: u64) {
    if flags & SHF_ALLOC == 0 {
        return;
    }
    if flags & SHF_WRITE == 0 {
        s.flash += size;
    } else {
        s.static_ram += size;
        if kind != SHT_NOBITS {
            s.flash += size;
        }
    }
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, ElfError> {
    b.get(at..at + 4)
        .map(|x| u32::from_le_bytes([x[0], x[1], x[2], x[3]]))
        .ok_or(ElfError::Truncated)
}

fn u16_at(b: &[u8], at: usize) -> Result<u16, ElfError> {
    b.get(at..at + 2)
        .map(|x| u16::from_le_bytes([x[0], x[1]]))
        .ok_or(ElfError::Truncated)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_counts_in_both_flash_and_ram_bss_only_in_ram_debug_in_neither() {
        let mut s = Sizes::default();
        add_section(&mut s, 1, SHF_ALLOC | 0x4, 1000); // .text
        add_section(&mut s, 1, SHF_ALLOC, 200); // .rodata
        add_section(&mut s, 1, SHF_ALLOC | SHF_WRITE, 16); // .data
        add_section(&mut s, SHT_NOBITS, SHF_ALLOC | SHF_WRITE, 64); // .bss
        add_section(&mut s, 1, 0, 5000); // .debug_info
        assert_eq!(
            s,
            Sizes {
                flash: 1216,
                static_ram: 80
            }
        );
    }

    #[test]
    fn a_non_elf_file_is_an_error() {
        assert_eq!(
            sizes(b"not an elf file at all, just some bytes padding it out to 52+"),
            Err(ElfError::NotElf32Le)
        );
    }
}
