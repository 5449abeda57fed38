/* QEMU microbit (BBC micro:bit v1, Nordic nRF51822, Cortex-M0): 256 KiB of flash at
   0x0000_0000 and 16 KiB of RAM at 0x2000_0000 (nRF51 reference manual, memory map). The
   replay data stays in the host's files (semihosting), never in this RAM. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 16K
}
