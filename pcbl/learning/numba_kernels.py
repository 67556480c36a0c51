"""The learners' hot loops compiled with numba (see :mod:`pcbl.learning.kernels`).

Every kernel does, element by element and in the same order of floating-point
operations, what the numpy and Python code it stands for does (in
:mod:`pcbl.learning.partial_rule`, :mod:`~pcbl.learning.qlearning` and
:class:`pcbl.learning.evaluation.Tree`), so both give bit-identical rules, statistics
and choices (``tests/test_learning_golden.py``, ``tests/test_learning_evaluation.py``).
No ``fastmath``: it would let LLVM reorder or fuse the arithmetic.
"""
from __future__ import annotations

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import trailing_zeros   # numba's count-trailing-zeros intrinsic


@njit(cache=True)
def active(pos, neg, top, packed, notobs):
    """Slots below ``top`` whose view is observed: pos & ~o == 0 and neg & o == 0.

    Every slot is written and the count advanced by the test's outcome: no branch to
    mispredict (which rules are active changes with every observation; the branching
    loop took three times as long)."""
    out = np.empty(top, np.int64)
    n = 0
    words = pos.shape[1]
    if words == 1:                                # one word: no inner loop
        o, no = packed[0], notobs[0]
        for s in range(top):
            out[n] = s
            n += ((pos[s, 0] & no) | (neg[s, 0] & o)) == 0
        return out[:n].copy()
    for s in range(top):
        miss = np.uint64(0)
        for w in range(words):
            miss |= (pos[s, w] & notobs[w]) | (neg[s, w] & packed[w])
        out[n] = s
        n += miss == 0
    return out[:n].copy()


@njit(cache=True)
def _better(r1, s1, r2, s2):
    """Rule (r1, s1) ranks before (r2, s2): more relevant, ties to the lower slot."""
    return r1 > r2 or (r1 == r2 and s1 < s2)


@njit(cache=True)
def winners(ac, rho, cmd_id, masks, n_comb, best_rho, best_slot):
    """The distinct winners of the valid combinations, ranked (relevance down, slot
    up), and each combination's position among them; ``order`` is empty when some
    combination has no rule in accordance.  ``ac`` is by slot.

    The most relevant active rule of each distinct command (ties: lower slot) is found
    in two passes over AC; then the commands are taken best first, each winning the
    combinations of its accordance mask (``masks[c]``: bit k = combination k) that no
    better one has won, until every combination has its winner.  That is the first
    rule in accordance in the ranking, and the winners come out in rank order.  Most
    commands are never looked at twice: those whose combinations are all won drop
    out of the search at once."""
    # Maxima and minima, not compare-and-branch: which rule wins changes with every
    # observation, and mispredicted branches made these loops twice as long.
    n_cmd, words = masks.shape[0], masks.shape[1]
    none = len(rho)                               # no rule (larger than every slot)
    for c in range(n_cmd):
        best_slot[c], best_rho[c] = none, -1.0    # below every relevance (>= 0)
    for j in range(len(ac)):
        s = ac[j]
        best_rho[cmd_id[s]] = max(best_rho[cmd_id[s]], rho[s])
    for j in range(len(ac)):                      # the lowest slot of that relevance
        s = ac[j]
        c = cmd_id[s]
        best_slot[c] = min(best_slot[c], s + np.int64(rho[s] != best_rho[c]) * none)
    cands = np.empty(n_cmd, np.int64)             # the commands of some active rule
    m = 0
    for c in range(n_cmd):
        cands[m] = c
        m += best_slot[c] != none
    left = np.zeros(words, np.uint64)             # the combinations not won yet
    for k in range(n_comb):
        left[k // 64] |= np.uint64(1) << np.uint64(k % 64)
    order = np.empty(n_comb, np.int64)
    position = np.empty(n_comb, np.int64)
    found, unwon = 0, n_comb
    while unwon > 0:
        b, keep = -1, 0
        for j in range(m):                        # the best command with unwon combinations
            c = cands[j]
            hit = np.uint64(0)
            for w in range(words):
                hit |= masks[c, w] & left[w]
            cands[keep] = c
            keep += hit != 0
            if hit != 0 and (b < 0 or _better(best_rho[c], best_slot[c], best_rho[b], best_slot[b])):
                b = c
        m = keep
        if b < 0:                                 # no rule in accordance with some combination
            return np.zeros(0, np.int64), position
        order[found] = best_slot[b]
        for w in range(words):
            won = masks[b, w] & left[w]
            left[w] ^= won
            while won:
                position[w * 64 + _bit_index(won)] = found
                unwon -= 1
                won &= won - np.uint64(1)         # without its lowest set bit
        found += 1
    return order[:found].copy(), position


@njit(cache=True)
def _bit_index(bit):
    """The index of the lowest set bit of ``bit`` (one instruction)."""
    return trailing_zeros(bit)


@njit(cache=True)
def ranks(order, ac, rho):
    """The rank of each of ``order`` (ranked distinct rules of ``ac``) among all of AC:
    how many active rules rank before it."""
    m = len(order)
    before = np.zeros(m + 1, np.int64)
    last = order[m - 1]
    for j in range(len(ac)):
        s = ac[j]
        if not _better(rho[s], s, rho[last], last):
            continue                              # after every winner (most rules)
        lo, hi = 0, m - 1                         # first winner that s ranks before
        while lo < hi:
            mid = (lo + hi) // 2
            if _better(rho[s], s, rho[order[mid]], order[mid]):
                hi = mid
            else:
                lo = mid + 1
        before[lo] += 1
    out = np.empty(m, np.int64)
    total = 0
    for j in range(m):
        total += before[j]
        out[j] = total
    return out


@njit(cache=True)
def statistics_update(ant, q, t_q, t_e, t_i, t_c, t_rho, conf, alpha, eta, e_bar):
    """Algorithm 6.3 for the rules of ``ant``, in the order the pseudocode writes it
    (the arithmetic of ``PartialRuleLearner._statistics_update``).  Returns
    winner(AC_ant, a) after the update (the first of the largest relevance), -1 if
    ``ant`` is empty."""
    w, top = -1, -np.inf
    for j in range(len(ant)):
        s = ant[j]
        i = t_i[s]
        m = max(alpha, 1.0 / (i + 1.0))
        qw = t_q[s] * (1.0 - m) + q * m
        ew = t_e[s] * (1.0 - m) + abs(qw - q) * m
        c = t_c[s]
        eps = ew * c + e_bar * (1.0 - c)
        inside = abs(q - qw) <= 2.0 * eps         # selects, not branches (see active)
        i = i + 1 if inside else min(eta - 1, i - 1)
        t_i[s] = i
        t_q[s], t_e[s] = qw, ew
        k = min(i, eta)
        c = conf[k if k >= 0 else k + len(conf)]  # numpy's indexing of the lookup table
        t_c[s] = c
        t_rho[s] = r = c / (1.0 + ew)
        better = r > top                          # relevance >= 0 > -inf: the first is taken
        w = s if better else w
        top = r if better else top
    return w


@njit(cache=True)
def _similarity(q1, eps1, q2, eps2):
    """|I_w ∩ I_w'| / max{|I_w|, |I_w'|} (``confidence.similarity_of_intervals``)."""
    lo1, hi1 = q1 - 2.0 * eps1, q1 + 2.0 * eps1
    lo2, hi2 = q2 - 2.0 * eps2, q2 + 2.0 * eps2
    inter = max(0.0, min(hi1, hi2) - max(lo1, lo2))
    width = max(hi1 - lo1, hi2 - lo2)
    if width > 0:
        return inter / width
    return 1.0 if q1 == q2 else 0.0


@njit(cache=True)
def redundant(top, ids, children, parent1, parent2, t_i, t_q, t_e, t_c, eta, e_bar, lam):
    """The removable rules (live, not w∅, no live children) whose redundancy exceeds
    ``lam`` (section 6.2.3; ``PartialRuleLearner.redundancy``), by slot."""
    out = np.empty(top, np.int64)
    n = 0
    for s in range(1, top):
        if ids[s] < 0 or children[s] != 0:
            continue
        a, b = parent1[s], parent2[s]
        if a < 0 or t_i[s] < eta:
            continue
        es = t_e[s] * t_c[s] + e_bar * (1.0 - t_c[s])
        ea = t_e[a] * t_c[a] + e_bar * (1.0 - t_c[a])
        eb = t_e[b] * t_c[b] + e_bar * (1.0 - t_c[b])
        red = max(_similarity(t_q[s], es, t_q[a], ea), _similarity(t_q[s], es, t_q[b], eb))
        if red > lam:
            out[n] = s
            n += 1
    return out[:n].copy()


@njit(cache=True)
def low_creation_error(top, ids, children, creation_error, err):
    """The removable rules created with an error below ``err``, by slot."""
    out = np.empty(top, np.int64)
    n = 0
    for s in range(1, top):
        if ids[s] >= 0 and children[s] == 0 and creation_error[s] < err:
            out[n] = s
            n += 1
    return out[:n].copy()


@njit(cache=True)
def observe(obs, full, pos, neg, top, ant, version, removed_at, cmd_id, command_acc, a):
    """AC of the boolean observation ``obs`` (packed here) and AC_ant(a): the rules of
    ``ant`` (taken at removal count ``version``) not removed since whose command is in
    accordance with ``a`` (``PartialRuleLearner.observe``), looked up per command (a
    small table that stays in cache, where the rules' rows do not)."""
    packed = np.zeros(len(full), np.uint64)
    for k in range(len(obs)):
        if obs[k]:
            packed[k // 64] |= np.uint64(1) << np.uint64(k % 64)
    ac = active(pos, neg, top, packed, full & ~packed)
    out = np.empty(len(ant), np.int64)
    n = 0
    for j in range(len(ant)):                    # branch-free, as in active
        s = ant[j]
        out[n] = s
        n += (removed_at[s] <= version) & command_acc[cmd_id[s], a]
    return ac, out[:n].copy()


@njit(cache=True)
def _epsilon(t_e, t_c, s, e_bar):
    return t_e[s] * t_c[s] + e_bar * (1.0 - t_c[s])


@njit(cache=True)
def evaluate_brute(ac, rho, cmd_id, masks, n_comb, best_rho, best_slot, t_q, t_e, t_c, e_bar, d):
    """Algorithm 6.2: the winners, one guess q_w + 2 u_k ε_w per combination k, and the
    combinations of the largest guess (``per_combination``).  ``d``: uniform draws on
    [0, 1); u = 2 d - 1 is the value ``Generator.uniform(-1, 1)`` makes of the same
    draw, bit for bit.  Returns each combination's winner (a slot; empty when some
    combination has no rule in accordance), the winners' q and guesses (rows 0 and 1),
    v, the largest guess, its combinations, and AC's relevances (the positions of the
    winners in the ranking of AC are counted from them when read)."""
    order, position = winners(ac, rho, cmd_id, masks, n_comb, best_rho, best_slot)
    won = np.empty(n_comb, np.int64)
    vg = np.empty((2, n_comb))
    if len(order) == 0:
        return won[:0], vg, 0.0, 0.0, won[:0], rho[:0]
    value, top = -np.inf, -np.inf
    for k in range(n_comb):
        won[k] = s = order[position[k]]
        vg[0, k] = qk = t_q[s]
        vg[1, k] = g = qk + 2.0 * _epsilon(t_e, t_c, s, e_bar) * (2.0 * d[k] - 1.0)
        value, top = max(value, qk), max(top, g)
    return won, vg, value, top, np.flatnonzero(vg[1] == top), rho[ac]


@njit(cache=True)
def evaluate_tree(ac, rho, cmd_id, masks, n_comb, best_rho, best_slot, t_q, t_e, t_c, e_bar, d):
    """The outcome of Algorithms 6.6-6.7 from the winners: the rule of rank j guesses
    from u = 2 ``d[j]`` - 1 (as ``evaluate_brute``); v, the largest guess (the first
    winner in the ranking on ties: the strict > of Algorithm 6.7) and the combinations
    of that winner.  Positions are ranks in AC: each combination's winner's, and the
    best one's; rows 0 and 1 of ``vg`` are each combination's winner's q and guess;
    AC's relevances too."""
    order, position = winners(ac, rho, cmd_id, masks, n_comb, best_rho, best_slot)
    ranked = np.empty(len(position), np.int64)
    vg = np.empty((2, n_comb))
    if len(order) == 0:
        return ranked[:0], vg, 0.0, 0.0, 0, ranked[:0], rho[:0]
    rank = ranks(order, ac, rho)
    guess = np.empty(len(order))
    best, value, top = 0, -np.inf, -np.inf
    for j in range(len(order)):
        s, r = order[j], rank[j]
        guess[j] = g = t_q[s] + 2.0 * _epsilon(t_e, t_c, s, e_bar) * (2.0 * d[r] - 1.0)
        value = max(value, t_q[s])
        if g > top:
            best, top = r, g
    for k in range(n_comb):
        j = position[k]
        ranked[k] = rank[j]
        vg[0, k], vg[1, k] = t_q[order[j]], guess[j]
    return ranked, vg, value, top, best, np.flatnonzero(ranked == best), rho[ac]


@njit(cache=True)
def goodness(ac, rho, cmd_id, masks, n_comb, best_rho, best_slot, t_q):
    """v = max over combinations of q_winner (Algorithm 6.3); NaN when some
    combination has no rule in accordance."""
    order, _ = winners(ac, rho, cmd_id, masks, n_comb, best_rho, best_slot)
    if len(order) == 0:
        return np.nan
    v = -np.inf
    for s in order:
        v = max(v, t_q[s])
    return v


# -- Q-learning (Algorithm 4.1) -------------------------------------------------------
@njit(cache=True)
def q_greedy(q, s, u):
    """The combination of largest Q(s, .), ties broken by ``u`` in [0, 1) as
    ``QLearner._greedy`` does: the int(u n)-th of the n tied ones."""
    top = q[s, 0]
    for a in range(1, q.shape[1]):
        top = max(top, q[s, a])
    n = 0
    for a in range(q.shape[1]):
        n += q[s, a] == top
    k = int(u * n)
    for a in range(q.shape[1]):
        if q[s, a] == top:
            if k == 0:
                return a
            k -= 1
    return -1


@njit(cache=True)
def q_update(q, s, a, s2, reward, alpha, gamma):
    """Q(s, a) <- (1 - alpha) Q(s, a) + alpha (r + gamma max Q(s2, .)); s2 < 0: terminal."""
    target = reward
    if s2 >= 0:
        top = q[s2, 0]
        for b in range(1, q.shape[1]):
            top = max(top, q[s2, b])
        target = reward + gamma * top
    q[s, a] = (1.0 - alpha) * q[s, a] + alpha * target


@njit(cache=True)
def composed_pairs(cand, score, bound, pos, neg, cmd):
    """The compositions w1 ⊕ w2 of the pairs of ``cand`` whose scores sum below
    ``bound`` and that could be used (consistent view, compatible commands), in the
    order of ``PartialRuleLearner._new_pairs``: by summed score, then by the positions
    of the pair; their members, views, commands and syntactic keys (the bytes
    ``RuleTable.key`` makes)."""
    n = len(cand)
    ia = np.empty(n * (n - 1) // 2, np.int64)
    ib = np.empty_like(ia)
    total = np.empty(len(ia))
    m = 0
    for x in range(n):                            # pairs by position: the ties' order
        for y in range(x + 1, n):
            t = score[x] + score[y]
            if t < bound:
                ia[m], ib[m], total[m] = x, y, t
                m += 1
    order = np.argsort(total[:m], kind="mergesort")
    words, motors = pos.shape[1], cmd.shape[1]
    out_a = np.empty(m, np.int64)
    out_b = np.empty(m, np.int64)
    out_pos = np.empty((m, words), np.uint64)
    out_neg = np.empty((m, words), np.uint64)
    out_cmd = np.empty((m, motors), np.int64)
    k = 0
    for j in order:
        a, b = cand[ia[j]], cand[ib[j]]
        ok = True
        for w in range(words):
            if (pos[a, w] & neg[b, w]) | (neg[a, w] & pos[b, w]) != 0:
                ok = False
        for mo in range(motors):
            if cmd[a, mo] >= 0 and cmd[b, mo] >= 0 and cmd[a, mo] != cmd[b, mo]:
                ok = False
        if not ok:
            continue
        out_a[k], out_b[k] = a, b
        for w in range(words):
            out_pos[k, w] = pos[a, w] | pos[b, w]
            out_neg[k, w] = neg[a, w] | neg[b, w]
        for mo in range(motors):
            out_cmd[k, mo] = max(cmd[a, mo], cmd[b, mo])
        k += 1
    keys = np.empty((k, 16 * words + 2 * motors), np.uint8)
    for j in range(k):
        keys[j, :8 * words] = out_pos[j].view(np.uint8)
        keys[j, 8 * words:16 * words] = out_neg[j].view(np.uint8)
        keys[j, 16 * words:] = out_cmd[j].astype(np.int16).view(np.uint8)
    return out_a[:k], out_b[:k], out_pos[:k], out_neg[:k], out_cmd[:k], keys


@njit(cache=True)
def q_update_and_choose(q, s, a, s2, reward, alpha, gamma, coin, pick, epsilon):
    """``q_update``, then the next slice's epsilon-greedy choice in ``s2`` (``QLearner.act``
    with the exploration draw ``coin``, ``pick``); -1 when ``s2`` is terminal."""
    q_update(q, s, a, s2, reward, alpha, gamma)
    if s2 < 0:
        return -1
    if coin < epsilon:
        return pick
    return q_greedy(q, s2, (coin - epsilon) / (1.0 - epsilon))


# -- the evaluation tree (Algorithms 6.6 and 6.7) -------------------------------------
@njit(cache=True)
def _meets(a, b):
    """Whether the bit sets ``a`` and ``b`` (words) share a bit."""
    for w in range(len(a)):
        if a[w] & b[w]:
            return True
    return False


@njit(cache=True)
def _grown(arr, size):
    out = np.empty((size,) + arr.shape[1:], arr.dtype)
    out[:len(arr)] = arr
    return out


@njit(cache=True)
def tree_evaluate(cmd, rows, q, ga, value_masks, n_values, all_mask, n_comb):
    """``Tree.evaluate`` (Algorithms 6.6-6.7) on arrays: the rules ``rows`` of the
    command table ``cmd`` (ranked; ``q``, ``ga`` by rank) are included one by one until
    every node is closed.  Nodes are rows of arrays (the combinations under each and
    those still under open nodes as bit words, the motor it splits on or -1 while open,
    its first child: the children of a node are consecutive, one per value), and the
    descent is a loop over an explicit path; a new leaf clears its combinations from
    the open sets of the nodes on its path, as ``Tree._include`` does on its way back.

    Returns (closed, v, largest guess, its rank, candidate combinations, the rank of
    each combination's leaf, rules used, leaves)."""
    words, n_motors = len(all_mask), cmd.shape[1]
    cap = 256
    mask = np.empty((cap, words), np.uint64)
    open_ = np.empty((cap, words), np.uint64)
    fixed = np.empty(cap, np.int64)
    motor = np.empty(cap, np.int64)
    child = np.empty(cap, np.int64)
    mask[0], open_[0], fixed[0], motor[0] = all_mask, all_mask, 0, -1
    nodes = 1
    win = np.full(n_comb, -1, np.int64)
    cand = np.zeros(words, np.uint64)
    accord = np.empty(words, np.uint64)
    path = np.empty(n_motors + 2, np.int64)
    step = np.empty(n_motors + 2, np.int64)     # -1: not entered yet; else the next child
    value, guess, best, leaves = -np.inf, -np.inf, -1, 0
    for pos in range(len(rows)):
        row = cmd[rows[pos]]
        motors = 0
        accord[:] = all_mask
        for m in range(n_motors):
            if row[m] >= 0:
                motors |= 1 << m
                for w in range(words):
                    accord[w] &= value_masks[m, row[m], w]
        if not _meets(open_[0], accord):
            continue
        depth, path[0], step[0] = 0, 0, -1
        while depth >= 0:
            n = path[depth]
            if step[depth] < 0:                   # entering n (Algorithm 6.7)
                if motor[n] < 0:
                    rest = motors & ~fixed[n]
                    if rest == 0:                 # transform into a leaf
                        leaves += 1
                        for w in range(words):
                            bits = mask[n, w]
                            while bits:
                                win[w * 64 + _bit_index(bits)] = pos
                                bits &= bits - np.uint64(1)
                        if ga[pos] > guess:       # the strict > of Algorithm 6.7
                            guess, best = ga[pos], pos
                            cand[:] = mask[n]
                        elif pos == best:         # another leaf of the best rule
                            for w in range(words):
                                cand[w] |= mask[n, w]
                        value = max(value, q[pos])
                        for d in range(depth + 1):    # closed: out of every open set above
                            for w in range(words):
                                open_[path[d], w] &= ~mask[n, w]
                        depth -= 1
                        continue
                    m = _bit_index(np.uint64(rest))   # open node: extend it by its first motor
                    if nodes + n_values[m] > cap:
                        cap *= 2
                        mask, open_ = _grown(mask, cap), _grown(open_, cap)
                        fixed, motor, child = _grown(fixed, cap), _grown(motor, cap), _grown(child, cap)
                    motor[n], child[n] = m, nodes
                    for v in range(n_values[m]):
                        for w in range(words):
                            mask[nodes, w] = mask[n, w] & value_masks[m, v, w]
                            open_[nodes, w] = mask[nodes, w]
                        fixed[nodes], motor[nodes] = fixed[n] | 1 << m, -1
                        nodes += 1
                v = row[motor[n]]
                if v >= 0:                        # the one compatible subtree holds them all
                    step[depth] = n_values[motor[n]]
                    depth += 1
                    path[depth], step[depth] = child[n] + v, -1
                    continue
                step[depth] = 0
            j = step[depth]                       # a free motor: every subtree with open
            if row[motor[n]] < 0 and j < n_values[motor[n]]:   # combinations in accordance
                step[depth] = j + 1
                c = child[n] + j
                if _meets(open_[c], accord):
                    depth += 1
                    path[depth], step[depth] = c, -1
                continue
            depth -= 1
        done = True
        for w in range(words):
            done &= open_[0, w] == 0
        if done:                                  # every node closed: stop early
            return True, value, guess, best, _set_bits(cand, n_comb), win, pos + 1, leaves
    return False, value, guess, best, _set_bits(cand, n_comb), win, len(rows), leaves


@njit(cache=True)
def _set_bits(words, n):
    """The indices of the set bits of ``words`` below ``n``, ascending."""
    out = np.empty(n, np.int64)
    k = 0
    for j in range(n):
        out[k] = j
        k += (words[j // 64] >> np.uint64(j % 64)) & np.uint64(1)
    return out[:k].copy()
