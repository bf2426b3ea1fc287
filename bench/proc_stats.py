"""What /proc says about a process, as the benchmarks measure it: resident memory, CPU time
and children. One definition, so that the figures of every benchmark mean the same."""
import os


def rss_mb(pid):
    """Resident memory (VmRSS) in MB, or None once the process is gone."""
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def cpu_seconds(pid):
    """User + system CPU time of a process so far, or None once it is gone."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / float(os.sysconf("SC_CLK_TCK"))
    except (OSError, IndexError, ValueError):
        return None


def children_of(pid):
    """The direct children of a process: [(pid, comm)]."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % entry) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            if int(fields[1]) == pid:
                with open("/proc/%s/comm" % entry) as f:
                    out.append((int(entry), f.read().strip()))
        except OSError:
            pass
    return out
