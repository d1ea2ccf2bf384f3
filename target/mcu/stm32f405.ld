/* STM32F405 (Olimex STM32-H405; QEMU's netduinoplus2): 1 MiB flash at 0x08000000 (aliased at 0
   when booting from flash), 128 KiB SRAM at 0x20000000 (SRAM1 and SRAM2, contiguous). The
   64 KiB CCM RAM at 0x10000000 is not used: QEMU 7.2 does not map it.
   Flash sector 11 (the last 128 KiB, 0x080E0000) is reserved for the boot record
   (rrr/shell/boot_config.hpp), written by scripts/flash-firmware.sh and never by the image itself, so the
   image may use sectors 0-10 (896 KiB); the footprint targets are far tighter. */
ENTRY(Reset_Handler)
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 896K
  BOOTREC (r) : ORIGIN = 0x080E0000, LENGTH = 128K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
STACK_SIZE = 0x1000; /* 4 KiB: the golden run peaks at ~2.7 KiB (printed by the image) */
_boot_record = ORIGIN(BOOTREC);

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
