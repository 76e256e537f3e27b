#!/usr/bin/env python3
"""Instructions executed per call of the flight build's controllers on an emulated Cortex-M.

Loads the ELF that `cd flight && cargo build --release` writes, calls each `slung_flight_*`
function of flight/src/main.rs on each of its input cases in Unicorn 2, counts every
instruction executed from the call to the return (the callee's own, libm's, the software double
precision of compiler-builtins, memcpy, ...), checks that the returned number (a tension, a body
rate, a torque) is bit for bit the host's (SLUNG_FLIGHT_EXPECTED_BITS in flight/src/lib.rs, which
`cd flight && cargo test --target x86_64-unknown-linux-gnu` checks on the host: so the emulation
computed what the host computes), and prints the counts, per call and per group of functions,
and the code size of each call: the bytes of every function it executed in either case (its
entry function with what LTO inlined into it, the generated functions it calls, libm, ...).

    python3 -m venv /tmp/flight-venv && /tmp/flight-venv/bin/pip install unicorn pyelftools
    (cd flight && cargo build --release)
    /tmp/flight-venv/bin/python flight/count_instructions.py

The CPU (`--cpu`):
- `m-class` (default): Unicorn's M-profile mode, which is always QEMU's Cortex-M33 model
  whatever CPU model is asked for (ARMv8-M Mainline with a single-precision FPU, a superset of
  the ARMv7E-M + FPv4-SP that thumbv7em-none-eabihf targets): the build as `cargo build
  --release` makes it, f64 in software as on a Cortex-M4F.
- `max`: QEMU's A-profile `max` CPU in Thumb state (ARMv8 AArch32: Thumb-2 and the ARMv8
  floating point of a Cortex-M7, VSEL, VRINT, double precision), for a build with
  `RUSTFLAGS="-C target-cpu=cortex-m7"` (f64 on the FPU, as on a Cortex-M7 with the
  double-precision FPU): Unicorn's M-profile CPU has no double precision. An M-profile-only
  instruction would stop the run with an error rather than miscount.
The count is of the instructions of the binary, the same on any CPU that runs them.

An instruction count is not a cycle count: Unicorn does not model the pipeline, the flash wait
states or the FPU's latencies (docs/flight.md).
"""

import argparse
import bisect
import collections
import json
import os
import struct
import sys

from elftools.elf.elffile import ELFFile
from unicorn import UC_ARCH_ARM, UC_HOOK_CODE, UC_MODE_MCLASS, UC_MODE_THUMB, Uc, UcError
from unicorn import arm_const as arm

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_ELF = os.path.join(
    HERE, "..", "target", "flight", "thumbv7em-none-eabihf", "release", "slung-flight"
)

# flight/link.x's memory map.
FLASH = (0x0800_0000, 1 << 20)
RAM = (0x2000_0000, 128 << 10)
# Where the measured function returns to (LR): mapped, beyond the image, never executed.
RETURN = FLASH[0] + FLASH[1] - 0x100
CASES = (0, 1)

# The calls, in the order of SLUNG_FLIGHT_EXPECTED_BITS (flight/src/lib.rs: the numbers that
# they return on the host, as to_bits), and the type each returns.
CALLS = [
    ("slung_flight_gen_c3_f32", "f32"),
    ("slung_flight_gen_linear_f32", "f32"),
    ("slung_flight_runtime_c3_f64", "f64"),
    ("slung_flight_runtime_linear_f64", "f64"),
    ("slung_flight_gen_lq_c5_rates_f32", "f32"),
    ("slung_flight_gen_lq_c5_torque_f32", "f32"),
    ("slung_flight_gen_lq_smooth_rates_f32", "f32"),
    ("slung_flight_gen_lq_smooth_torque_f32", "f32"),
    ("slung_flight_estimator_period_f64", "f64"),
    ("slung_flight_gen_estimator_models_f32", "f32"),
]

# The calls of a build with `--features team` (flight/src/team.rs), in the order of
# SLUNG_FLIGHT_TEAM_EXPECTED_BITS; measured when the ELF has them.
TEAM_CALLS = [
    ("slung_flight_gen_team_n3_c5_rates_f32", "f32"),
]


def group_of(name):
    """The part of the build a function belongs to, from its (mangled) symbol name."""
    if "slung_generated" in name:
        return "generated chain"
    if "slung_runtime" in name:
        return "runtime (checks, conversion)"
    if "nalgebra" in name or "simba" in name:
        return "nalgebra"
    if "libm" in name:
        return "libm"
    if "compiler_builtins" in name or name.startswith("__aeabi"):
        if "float" in name or "__aeabi_d" in name or "__aeabi_f" in name:
            return "soft float (compiler-builtins)"
        return "memcpy/memset (compiler-builtins)"
    # slung_flight_*: the entry functions of flight/src/lib.rs, with what LTO inlined into
    # them (the generated f32 command, where it is inlined).
    return "entry function and what it inlined"


class Image:
    def __init__(self, path):
        with open(path, "rb") as f:
            elf = ELFFile(f)
            if elf["e_machine"] != "EM_ARM":
                sys.exit(f"{path}: not an ARM ELF")
            self.segments = [
                (seg["p_vaddr"], seg.data())
                for seg in elf.iter_segments()
                if seg["p_type"] == "PT_LOAD" and seg["p_filesz"] > 0
            ]
            symtab = elf.get_section_by_name(".symtab")
            self.functions = {}
            self.sizes = {}
            self.objects = {}
            starts = {}
            for sym in symtab.iter_symbols():
                if sym["st_info"]["type"] == "STT_OBJECT":
                    self.objects[sym.name] = (sym["st_value"], sym["st_size"])
                if sym["st_info"]["type"] == "STT_FUNC" and sym["st_value"]:
                    start = sym["st_value"] & ~1
                    starts[start] = sym.name
                    self.functions[sym.name] = start
                    self.sizes[sym.name] = sym["st_size"]
            self.starts = sorted(starts)
            self.names = [starts[a] for a in self.starts]

    def group_sizes(self):
        sizes = collections.Counter()
        for name, size in self.sizes.items():
            sizes[group_of(name)] += size
        return sizes

    def function_at(self, address):
        i = bisect.bisect_right(self.starts, address) - 1
        return self.names[i] if i >= 0 else "?"


def machine(image, cpu):
    if cpu == "m-class":
        uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
    else:
        uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB)
        uc.ctl_set_cpu_model(arm.UC_CPU_ARM_MAX)
    uc.mem_map(*FLASH)
    uc.mem_map(*RAM)
    for address, data in image.segments:
        uc.mem_write(address, data)
    # The FPU on, as the reset handler does (CPACR: CP10 and CP11 full access; on the
    # A-profile CPU also FPEXC.EN).
    uc.reg_write(arm.UC_ARM_REG_C1_C0_2, uc.reg_read(arm.UC_ARM_REG_C1_C0_2) | (0xF << 20))
    if cpu != "m-class":
        uc.reg_write(arm.UC_ARM_REG_FPEXC, 1 << 30)
    return uc


def call(uc, image, name, arg):
    """Runs name(arg) to its return; the instruction addresses executed, counted."""
    counts = collections.Counter()

    def on_instruction(_uc, address, _size, _data):
        counts[address] += 1

    hook = uc.hook_add(UC_HOOK_CODE, on_instruction)
    uc.reg_write(arm.UC_ARM_REG_SP, RAM[0] + RAM[1])
    uc.reg_write(arm.UC_ARM_REG_LR, RETURN | 1)
    uc.reg_write(arm.UC_ARM_REG_R0, arg)
    try:
        uc.emu_start(image.functions[name] | 1, RETURN, count=50_000_000)
    except UcError as e:
        pc = uc.reg_read(arm.UC_ARM_REG_PC)
        sys.exit(f"{name}({arg}): {e} at pc 0x{pc:08x} ({image.function_at(pc)})")
    finally:
        uc.hook_del(hook)
    pc = uc.reg_read(arm.UC_ARM_REG_PC)
    if pc & ~1 != RETURN:
        sys.exit(f"{name}({arg}): stopped at 0x{pc:08x}, not at the return")
    return counts


def returned_bits(uc, kind):
    if kind == "f32":
        return uc.reg_read(arm.UC_ARM_REG_S0) & 0xFFFF_FFFF
    return uc.reg_read(arm.UC_ARM_REG_D0) & 0xFFFF_FFFF_FFFF_FFFF


def value(bits, kind):
    if kind == "f32":
        return struct.unpack("<f", struct.pack("<I", bits))[0]
    return struct.unpack("<d", struct.pack("<Q", bits))[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("elf", nargs="?", default=DEFAULT_ELF)
    parser.add_argument("--cpu", choices=["m-class", "max"], default="m-class")
    parser.add_argument("--json", action="store_true", help="one JSON object instead of text")
    parser.add_argument("--top", type=int, default=0, help="also list the N busiest functions")
    args = parser.parse_args()

    image = Image(args.elf)
    uc = machine(image, args.cpu)

    init = call(uc, image, "slung_flight_init", 0)
    if uc.reg_read(arm.UC_ARM_REG_R0) & 0xFF != 1:
        sys.exit("slung_flight_init rejected the parameters")

    calls = list(CALLS)
    expected = {}
    tables = [("SLUNG_FLIGHT_EXPECTED_BITS", CALLS)]
    if "SLUNG_FLIGHT_TEAM_EXPECTED_BITS" in image.objects:
        tables.append(("SLUNG_FLIGHT_TEAM_EXPECTED_BITS", TEAM_CALLS))
        calls += TEAM_CALLS
    for table, table_calls in tables:
        address, size = image.objects[table]
        bits = struct.unpack(f"<{size // 8}Q", uc.mem_read(address, size))
        for i, (name, _) in enumerate(table_calls):
            for j, case in enumerate(CASES):
                expected[(name, case)] = bits[i * len(CASES) + j]

    results = []
    failed = False
    executed = collections.defaultdict(set)
    for name, kind in calls:
        for case in CASES:
            counts = call(uc, image, name, case)
            bits = returned_bits(uc, kind)
            again = call(uc, image, name, case)
            total = sum(counts.values())
            if sum(again.values()) != total:
                sys.exit(f"{name}({case}): {total} then {sum(again.values())} instructions")
            groups = collections.Counter()
            functions = collections.Counter()
            for address, n in counts.items():
                f = image.function_at(address)
                executed[name].add(f)
                functions[f] += n
                groups[group_of(f)] += n
            ok = bits == expected[(name, case)]
            failed |= not ok
            results.append(
                {
                    "function": name,
                    "case": case,
                    "instructions": total,
                    "result": value(bits, kind),
                    "matches_host": ok,
                    "groups": dict(groups.most_common()),
                    "functions": dict(functions.most_common(args.top)) if args.top else {},
                }
            )

    sizes = {name: image.sizes[name] for name, _ in calls}
    # Per call, the code it runs: every function it executed in either case, by group.
    code = {}
    for name, _ in calls:
        groups = collections.Counter()
        for f in executed[name]:
            groups[group_of(f)] += image.sizes.get(f, 0)
        code[name] = {"bytes": sum(groups.values()), "groups": dict(groups.most_common())}
    if args.json:
        print(json.dumps({"cpu": args.cpu, "elf": args.elf, "init_instructions":
                          sum(init.values()), "calls": results, "sizes": sizes,
                          "code": code, "group_sizes": dict(image.group_sizes())}, indent=2))
    else:
        print(f"{args.cpu} (Unicorn), {os.path.relpath(args.elf)}")
        print(f"slung_flight_init (two Controller::new): {sum(init.values())} instructions")
        for r in results:
            mark = "bit-exact with the host" if r["matches_host"] else "DIFFERS FROM THE HOST"
            print(f"{r['function']}({r['case']}): {r['instructions']} instructions, "
                  f"returns {r['result']!r} ({mark})")
            for g, n in r["groups"].items():
                print(f"    {n:>9}  {g}")
            for f, n in r["functions"].items():
                print(f"    {n:>9}    {f}")
        print("code size of the entry functions (bytes, callees not included): "
              + ", ".join(f"{k} {v}" for k, v in sizes.items()))
        print("code size per call (bytes of every function it executed in either case):")
        for name, c in code.items():
            print(f"    {c['bytes']:>9}  {name}: "
                  + ", ".join(f"{g} {n}" for g, n in c["groups"].items()))
        print("code size of all functions by group (bytes): "
              + ", ".join(f"{g} {n}" for g, n in image.group_sizes().most_common()))
    if failed:
        sys.exit("a returned number differs from the host's (SLUNG_FLIGHT_EXPECTED_BITS)")


if __name__ == "__main__":
    main()
