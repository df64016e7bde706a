//! Calendar dates for log headers (ASC's `date` line, BLF's SYSTEMTIME), in UTC, from µs since
//! the Unix epoch and back. Civil-from-days after H. Hinnant's public-domain algorithm; a date
//! crate for two header fields would be more than the job.

const MONTHS: [&str; 12] = [
    "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
];
const DAYS: [&str; 7] = ["Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"];

/// A UTC date and time, to the millisecond, as SYSTEMTIME holds it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Civil {
    pub year: i64,
    pub month: u32,
    pub day: u32,
    /// 0 = Sunday.
    pub weekday: u32,
    pub hour: u32,
    pub minute: u32,
    pub second: u32,
    pub ms: u32,
}

pub fn civil(us: u64) -> Civil {
    let ms_all = us / 1000;
    let secs = ms_all / 1000;
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = yoe + era * 400 + i64::from(month <= 2);
    Civil {
        year,
        month,
        day,
        weekday: ((days + 4).rem_euclid(7)) as u32,
        hour: (rem / 3600) as u32,
        minute: (rem % 3600 / 60) as u32,
        second: (rem % 60) as u32,
        ms: (ms_all % 1000) as u32,
    }
}

fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y.rem_euclid(400);
    let mp = i64::from(if m > 2 { m - 3 } else { m + 9 });
    let doy = (153 * mp + 2) / 5 + i64::from(d) - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era.saturating_mul(146_097).saturating_add(doe - 719_468)
}

/// µs since the epoch of a UTC date; `None` before 1970 or for a date that does not exist.
pub fn from_civil(c: &Civil) -> Option<u64> {
    let days_in = [
        31,
        28 + u32::from(leap(c.year)),
        31,
        30,
        31,
        30,
        31,
        31,
        30,
        31,
        30,
        31,
    ];
    let ok = (1..=12).contains(&c.month)
        && c.day >= 1
        && c.day <= *days_in.get(c.month as usize - 1)?
        && c.hour < 24
        && c.minute < 60
        && c.second < 60
        && c.ms < 1000;
    let days = days_from_civil(c.year, c.month, c.day);
    if !ok || days < 0 {
        return None;
    }
    // A year far past any log's (a mangled `date` line) is no date, not an overflow.
    let s = (days as u64)
        .checked_mul(86_400)?
        .checked_add(u64::from(c.hour * 3600 + c.minute * 60 + c.second))?;
    s.checked_mul(1000)?
        .checked_add(u64::from(c.ms))?
        .checked_mul(1000)
}

fn leap(y: i64) -> bool {
    (y % 4 == 0 && y % 100 != 0) || y % 400 == 0
}

/// `Tue Dec 15 02:30:00.123 am 2026`, CANoe's spelling.
pub fn asc_date(us: u64) -> String {
    let c = civil(us);
    let h12 = if c.hour.is_multiple_of(12) {
        12
    } else {
        c.hour % 12
    };
    format!(
        "{} {} {:02} {h12:02}:{:02}:{:02}.{:03} {} {}",
        DAYS.get(c.weekday as usize).unwrap_or(&"Sun"),
        MONTHS.get(c.month as usize - 1).unwrap_or(&"Jan"),
        c.day,
        c.minute,
        c.second,
        c.ms,
        if c.hour < 12 { "am" } else { "pm" },
        c.year
    )
}

fn month_of(name: &str) -> Option<u32> {
    let n = name.to_ascii_lowercase();
    let german = [("mär", 3), ("mai", 5), ("okt", 10), ("dez", 12)];
    MONTHS
        .iter()
        .position(|m| m.eq_ignore_ascii_case(&n))
        .map(|i| i as u32 + 1)
        .or_else(|| german.iter().find(|(g, _)| n == *g).map(|(_, m)| *m))
}

/// Reads what `asc_date` writes, python-can's 24-hour spelling (no am/pm), and CANoe's German
/// month names. The weekday is not checked.
pub fn parse_asc_date(s: &str) -> Option<u64> {
    let t: Vec<&str> = s.split_whitespace().collect();
    let t = if t.first().and_then(|w| month_of(w)).is_some() {
        &t[..]
    } else {
        t.get(1..)?
    };
    let month = month_of(t.first()?)?;
    let day: u32 = t.get(1)?.parse().ok()?;
    let (hms, frac) = match t.get(2)?.split_once('.') {
        Some((a, b)) => (a, b),
        None => (*t.get(2)?, "0"),
    };
    let mut hms = hms.split(':').map(|x| x.parse::<u32>().ok());
    let (mut hour, minute, second) = (hms.next()??, hms.next()??, hms.next()??);
    // Three digits are CANoe's milliseconds; python-can 4.6.1 writes them without padding
    // (`40.10` for 10 ms), so up to three digits are a count of ms, as both writers mean it.
    let ms: u32 = match frac.len() {
        1..=3 => frac.parse().ok()?,
        _ => frac.get(..3)?.parse().ok()?,
    };
    let (ampm, year) = match (t.get(3), t.get(4)) {
        (Some(p), Some(y)) => (Some(p.to_ascii_lowercase()), y),
        (Some(y), None) => (None, y),
        _ => return None,
    };
    match ampm.as_deref() {
        Some("am") if hour == 12 => hour = 0,
        Some("pm") if hour < 12 => hour += 12,
        Some("am" | "pm") | None => {}
        Some(_) => return None,
    }
    let year: i64 = year.parse().ok()?;
    from_civil(&Civil {
        year,
        month,
        day,
        weekday: 0,
        hour,
        minute,
        second,
        ms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_both_ways() {
        assert_eq!(asc_date(0), "Thu Jan 01 12:00:00.000 am 1970");
        let us = 1_797_345_000_123_000;
        assert_eq!(asc_date(us), "Tue Dec 15 02:30:00.123 pm 2026");
        assert_eq!(parse_asc_date(&asc_date(us)), Some(us));
        assert_eq!(parse_asc_date("Tue Dec 15 14:30:00.123 2026"), Some(us));
        let ten_ms = parse_asc_date("Tue Dec 15 14:30:00.010 2026");
        assert_eq!(parse_asc_date("Tue Dec 15 14:30:00.10 2026"), ten_ms);
        assert_eq!(parse_asc_date("Tue Dec 15 14:30:00.123456 2026"), Some(us));
        assert_eq!(parse_asc_date("di dez 15 02:30:00.123 pm 2026"), Some(us));
        assert_eq!(
            parse_asc_date("Thu Feb 29 01:00:00 2024").map(|u| u > 0),
            Some(true)
        );
        for bad in [
            "Tue Feb 30 01:00:00 2026",
            "Tue Xyz 15 01:00:00 2026",
            "Tue Dec 15",
        ] {
            assert_eq!(parse_asc_date(bad), None, "{bad}");
        }
        let c = civil(951_782_400_000_000); // 2000-02-29
        assert_eq!((c.year, c.month, c.day, c.weekday), (2000, 2, 29, 2));
    }
}
