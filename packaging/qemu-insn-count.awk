# Guest instructions executed, from a qemu-user log written with `-d in_asm,exec,nochain`:
# each `IN:` block lists a translation block's guest instructions (one `0xPC:  hex  mnemonic` line each),
# each `Trace` line is one execution of a block (its guest PC is the 2nd field inside [...]); with `nochain`
# every execution is logged. Sum of (instructions in block) over executions = guest instructions retired
# (a block left early by a fault/exception is counted whole, which these runs do not hit).
/^IN:/ { inblk = 1; first = ""; n = 0; next }
inblk && /^0x[0-9a-f]+:/ { pc = substr($1, 3, length($1) - 3); if (first == "") first = pc; n++; next }
inblk && /^$/ { if (first != "") size[first] = n; inblk = 0; next }
/^Trace / {
  s = $0; sub(/^[^[]*\[/, "", s); split(s, f, "/"); pc = f[2]; sub(/^0+/, "", pc)
  if (pc in size) total += size[pc]; else missing++
  next
}
END { printf "%d\n", total; if (missing) printf "warning: %d block executions with no IN: block\n", missing > "/dev/stderr" }
