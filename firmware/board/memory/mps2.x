/* QEMU mps2-an386 (Arm AN386, Cortex-M4F) and mps2-an385 (Arm AN385, Cortex-M3), the same map:
   ZBT SSRAM1 (4 MiB at 0x0000_0000) holds code and read-only data, as flash does on an ECU;
   ZBT SSRAM2/3 (4 MiB at 0x2000_0000) is data RAM. The budgets in ci/budgets.toml, not these
   lengths, bound what the firmware may use. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
