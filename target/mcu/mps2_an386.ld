/* QEMU mps2-an386 (Cortex-M4): code in ZBT SSRAM1 at 0x00000000 (treated as flash), data in
   SSRAM2 at 0x20000000. The regions are sized like a small MCU (256 KiB flash, 64 KiB RAM)
   so the link fails if the image grows past them; the footprint targets are tighter still. */
ENTRY(Reset_Handler)
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 64K
}
STACK_SIZE = 0x1000; /* 4 KiB: the golden run peaks at ~2.7 KiB (printed by the image) */

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : {
    *(.text*)
    *(.rodata*)
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(.init_array*))
    __init_array_end = .;
    . = ALIGN(4);
  } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  _sidata = LOADADDR(.data);
  .data : {
    _sdata = .;
    *(.data*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH
  .bss (NOLOAD) : {
    _sbss = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM
  .stack (NOLOAD) : {
    . = ALIGN(8);
    _sstack = .;
    . = . + STACK_SIZE;
    _estack = .;
  } > RAM
}
