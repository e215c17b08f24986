#!/usr/bin/env python3
"""Coefficients of gaussian_phase_fast.h's H(z) = asin(sqrt(z)/2) / (sqrt(z)/2) on [0, 1].

Exact rationals throughout: the Taylor series (60 terms, remainder < 1e-36),
re-expanded in Chebyshev polynomials of t = 2z - 1, truncated at degree N
(argument, default 12) and turned back into powers of z. Prints the sum of the
dropped Chebyshev coefficients (a bound on the truncation error) and the
coefficients as doubles. Usage: python3 fit_theta2.py [N]
"""
from fractions import Fraction as F
from math import comb
import sys
N_T = 60
c = [F(comb(2*n, n), 16**n * (2*n+1)) for n in range(N_T)]
# Chebyshev on [0,1]: z = (t+1)/2. Compute monomial in t: p(t) = sum c_n ((t+1)/2)^n
deg = N_T
pt = [F(0)]*deg
for n in range(N_T):
    # ((t+1)/2)^n = sum_k comb(n,k) t^k / 2^n
    for k in range(n+1):
        pt[k] += c[n]*comb(n,k)/F(2**n)
# monomial t^k -> chebyshev: build T_k polys
T = [[F(1)], [F(0), F(1)]]
for k in range(2, deg):
    a = [F(0)] + [2*v for v in T[k-1]]
    b = T[k-2] + [F(0)]*(len(a)-len(T[k-2]))
    T.append([a[i]-b[i] for i in range(len(a))])
# solve for chebyshev coeffs: top-down
rem = pt[:]
ch = [F(0)]*deg
for k in range(deg-1, -1, -1):
    ch[k] = rem[k] / T[k][k]
    for i in range(k+1):
        rem[i] -= ch[k]*T[k][i]
N = int(sys.argv[1]) if len(sys.argv) > 1 else 12
print("tail", float(sum(abs(v) for v in ch[N+1:])))
# truncated cheb -> monomial in t -> monomial in z (t = 2z-1)
mt = [F(0)]*(N+1)
for k in range(N+1):
    for i,v in enumerate(T[k]): mt[i] += ch[k]*v
mz = [F(0)]*(N+1)
for i in range(N+1):
    # (2z-1)^i
    for k in range(i+1):
        mz[k] += mt[i]*comb(i,k)*F(2)**k*F(-1)**(i-k)
for k,v in enumerate(mz): print(k, repr(float(v)), float(v - c[k]) if k < N_T else 0)
