/* QEMU's MPS2 boards (AN386 Cortex-M4F, AN500 Cortex-M7): 4 MiB ZBT SSRAM
   at 0 for code, 4 MiB SSRAM at 0x2000_0000 for data. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM : ORIGIN = 0x20000000, LENGTH = 4M
}
