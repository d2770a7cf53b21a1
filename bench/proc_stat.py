"""The host's CPU counters (the first line of /proc/stat), for the benchmarks' busy and steal
shares: every benchmark prints the steal time over its run."""


def cpu_counters():
    """(busy, total, steal) jiffies of all cores since boot: total is user + nice + system + idle
    + iowait + irq + softirq + steal (guest time is inside user), busy is total less idle,
    iowait and steal."""
    with open("/proc/stat") as stat:
        fields = [int(x) for x in stat.readline().split()[1:9]]
    fields += [0] * (8 - len(fields))
    total = sum(fields)
    steal = fields[7]
    return total - fields[3] - fields[4] - steal, total, steal
