# Test vectors for gianduja's statistics, computed with R (Debian r-base-core 4.2.2):
#   Rscript designer/tests/r/vectors.R > designer/tests/r/vectors.txt
# Each line: name statistic p-value (17 significant digits).
options(digits = 17)
out <- function(name, t) cat(name, format(unname(t$statistic), digits = 17), format(t$p.value, digits = 17), "\n")

# Rank-sum tests (two-sided, exact = NULL, correct = TRUE: R's defaults).
x1 <- c(0.80, 0.83, 1.89, 1.04, 1.45, 1.38, 1.91, 1.64, 0.73, 1.46)
y1 <- c(1.15, 0.88, 0.90, 0.74, 1.21)
out("ranksum-exact", wilcox.test(x1, y1))
x2 <- c(1, 2, 2, 3, 4, 5, 5, 5)
y2 <- c(2, 3, 3, 6, 7, 7)
out("ranksum-ties", suppressWarnings(wilcox.test(x2, y2)))
x3 <- c(24000, 23500, 22980, 24000, 21000, 19990, 23500, 22000, 20500, 23999, 24000, 18000, 22500, 23100)
y3 <- c(15000, 16000, 24000, 12000, 17000, 15500, 16000, 19000, 14000, 18000, 21000, 16500, 13000, 17500)
out("ranksum-scores-ties", suppressWarnings(wilcox.test(x3, y3)))
x4 <- c(31.5, 12.25, 40.0, 7.75, 18.5, 22.0, 35.0, 9.5)
y4 <- c(30.0, 28.5, 41.0, 36.5, 44.0, 39.0, 25.5)
out("ranksum-exact-2", wilcox.test(x4, y4))
x5 <- seq(1, 100, by = 1.7)
y5 <- seq(3, 120, by = 2.1)
out("ranksum-large", wilcox.test(x5, y5))
# Ties with the statistic at its mean (no continuity correction: sign(0) is 0), and every value
# tied (σ = 0: p is NaN).
out("ranksum-at-mean", suppressWarnings(wilcox.test(c(60, 40), c(60, 40))))
out("ranksum-all-tied", suppressWarnings(wilcox.test(c(100, 100, 100), c(100, 100, 100))))

# Friedman tests (rows = blocks, columns = treatments).
m1 <- matrix(c(5.40, 5.50, 5.55, 5.85, 5.70, 5.75, 5.20, 5.60, 5.50, 5.55, 5.50, 5.40, 5.90, 5.85, 5.70,
               5.45, 5.55, 5.60, 5.40, 5.40, 5.35, 5.45, 5.50, 5.35, 5.25, 5.15, 5.00, 5.85, 5.80, 5.70,
               5.25, 5.20, 5.10, 5.65, 5.55, 5.45, 5.60, 5.35, 5.45, 5.05, 5.00, 4.95, 5.50, 5.50, 5.40,
               5.45, 5.55, 5.50, 5.55, 5.55, 5.35, 5.45, 5.50, 5.55, 5.50, 5.45, 5.25, 5.65, 5.60, 5.40,
               5.70, 5.65, 5.55, 6.30, 6.30, 6.25), nrow = 22, byrow = TRUE)
out("friedman-rounding", friedman.test(m1))
m2 <- matrix(c(24000, 20000, 12000, 18000,
               23000, 23000, 11000, 19000,
               22000, 21000, 21000, 17000,
               24000, 19000, 15000, 15000,
               21000, 22000, 9000, 16000,
               20000, 20000, 20000, 20000,
               23500, 18000, 14000, 21000), nrow = 7, byrow = TRUE)
out("friedman-scores-ties", friedman.test(m2))
m3 <- matrix(c(1, 2, 3, 4, 5,  2, 1, 4, 3, 5,  1, 3, 2, 5, 4,  2, 2, 3, 3, 1,  5, 4, 3, 2, 1,  1, 2, 3, 4, 5), nrow = 6, byrow = TRUE)
out("friedman-5", friedman.test(m3))

# Signed-rank tests (paired, two-sided).
out("signedrank-exact", wilcox.test(c(1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30),
                                    c(0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29), paired = TRUE))
out("signedrank-ties", suppressWarnings(wilcox.test(c(1, 1, 2, -3, 4, 0, 2), paired = FALSE, mu = 0)))
out("signedrank-at-mean", suppressWarnings(wilcox.test(c(1, -1, 2, -2), paired = FALSE, mu = 0)))

# Student t quantiles for the rank-interval widths.
cat("qt-0.975-6", format(qt(0.975, 6), digits = 17), "\n")
cat("qt-0.975-39", format(qt(0.975, 39), digits = 17), "\n")
